#include "support.h"

#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include <gtest/gtest.h>

namespace selene_test {
namespace {

namespace fs = std::filesystem;

// The process's own folder, removed at exit by the process that made it
// (not by a forked child that exits).
class ProcessDir {
 public:
  ProcessDir() : pid_(getpid()), path_(fs::path(::testing::TempDir()) / ("selene-" + std::to_string(pid_))) {}
  ~ProcessDir() {
    std::error_code ec;
    if (getpid() == pid_ && !std::getenv("SELENE_TEST_KEEP_TMP")) fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  pid_t pid_;
  fs::path path_;
};

std::string Sanitise(std::string s) {
  for (char& c : s) {
    if (c == '/' || c == ' ') c = '_';
  }
  return s;
}

// The running test's own folder (created, not emptied).
fs::path TestDir() {
  static ProcessDir process;
  std::string test = "no_test";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    test = std::string(info->test_suite_name()) + "." + info->name();
  }
  const fs::path d = process.path() / Sanitise(test);
  fs::create_directories(d);
  return d;
}

}  // namespace

fs::path DataDir() {
  if (const char* d = std::getenv("SELENE_TEST_DATA_DIR"); d && *d) return d;
  return fs::path(SourceDir()) / "tests/data";
}

fs::path DataFile(const std::string& relative) {
  const fs::path p = DataDir() / relative;
  if (!fs::is_regular_file(p)) {
    throw std::runtime_error("test data file missing: " + p.string() +
                             " (the suite's data is committed under tests/data; see tests/data/SOURCES.md)");
  }
  return p;
}

fs::path TempDir(const std::string& name) {
  const fs::path d = TestDir() / Sanitise(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

fs::path TempPath(const std::string& name) { return TestDir() / name; }

}  // namespace selene_test
