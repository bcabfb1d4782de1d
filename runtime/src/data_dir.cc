#include "selene/runtime/data_dir.h"

#include <cstdlib>
#include <string>
#include <system_error>

#include "selene/runtime/check.h"

namespace selene {
namespace {

namespace fs = std::filesystem;

// The executable's own folder, as the kernel knows it: symbolic links to the
// binary (a /usr/local/bin/selene pointing into /opt) are resolved, and the
// working directory does not matter.
fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  SELENE_THROW_UNLESS(!ec, "Selene's data folder: cannot read /proc/self/exe to find the executable's folder ({}); "
                      "set SELENE_DATA_DIR to the share/selene folder of an install",
                      ec.message());
  return exe.parent_path();
}

bool IsFolder(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// WANTED (a relative path, or empty) goes into the message: what the caller
// was after tells the user more than "not found".
fs::path FindDataDir(std::string_view wanted) {
  const std::string what = wanted.empty() ? std::string() : fmt::format(" (for {})", wanted);
  if (const char* env = std::getenv("SELENE_DATA_DIR"); env != nullptr && *env != '\0') {
    const fs::path dir(env);
    SELENE_THROW_UNLESS(IsFolder(dir), "SELENE_DATA_DIR={}: not a folder{} (it should name Selene's data folder, the "
                        "share/selene of an install); unset it to use the one beside the executable",
                        dir.string(), what);
    return dir;
  }
  const fs::path exe_dir = ExecutableDir();
  const fs::path build_tree = exe_dir / "share" / "selene";
  if (IsFolder(build_tree)) return build_tree;
  const fs::path installed = (exe_dir / ".." / "share" / "selene").lexically_normal();
  if (IsFolder(installed)) return installed;
  throw Error(fmt::format("Selene's data folder{} not found: SELENE_DATA_DIR is not set and neither {} (a build tree) "
                          "nor {} (an install) exists beside the executable; set SELENE_DATA_DIR to the share/selene "
                          "folder of an install",
                          what, build_tree.string(), installed.string()));
}

}  // namespace

fs::path DataDir() { return FindDataDir({}); }

fs::path DataFile(std::string_view relative) {
  const fs::path dir = FindDataDir(relative);
  const fs::path file = dir / relative;
  std::error_code ec;
  const char* env = std::getenv("SELENE_DATA_DIR");
  SELENE_THROW_UNLESS(fs::exists(file, ec), "{}: missing from Selene's data folder {} ({}); reinstall Selene, or set "
                      "SELENE_DATA_DIR to a complete data folder (the share/selene of an install)",
                      file.string(), dir.string(),
                      env != nullptr && *env != '\0' ? "SELENE_DATA_DIR" : "the one beside the executable");
  return file;
}

}  // namespace selene
