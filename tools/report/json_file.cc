#include "report/json_file.h"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "selene/runtime/check.h"

namespace selene::report {

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  // the temporary's name is this process's own: parallel writers of one
  // folder (sweep workers) never share it
  const std::filesystem::path tmp = fmt::format("{}.{}.tmp", path.string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: cannot write (does the folder exist?)", path.string());
    out << text;
    out.flush();
    SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: write failed (disk full?)", path.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(fmt::format("{}: cannot move the written file into place", path.string()));
  }
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& j) { WriteTextFile(path, j.dump(2) + "\n"); }

}  // namespace selene::report
