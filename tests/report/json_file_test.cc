// The one writer of report files (report/json_file.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "report/json_file.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::report {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(JsonFile, WritesReplacesAndLeavesNoTemporary) {
  const fs::path dir = selene_test::TempDir("json");
  WriteJsonFile(dir / "report.json", {{"a", 1}});
  EXPECT_EQ(Read(dir / "report.json"), "{\n  \"a\": 1\n}\n");
  WriteJsonFile(dir / "report.json", {{"b", 2}});
  EXPECT_EQ(nlohmann::json::parse(Read(dir / "report.json"))["b"], 2);
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(JsonFile, AFileThatCannotBeWrittenIsAnErrorNamingIt) {
  const fs::path missing = selene_test::TempDir("json_bad") / "no/such/folder/report.json";
  try {
    WriteJsonFile(missing, {{"a", 1}});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace selene::report
