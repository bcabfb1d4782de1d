// Enforces ARCHITECTURE.md's one direction of dependencies from the #include
// lines of every module, and keeps third-party types out of public headers.
//
//   runtime <- terrain_cache <- vehicle <- render
//                                  ^
//                                  io <- hmi_bridge
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support.h"

namespace {

namespace fs = std::filesystem;

struct Module {
  std::string folder;
  std::string include_prefix;  // selene/<prefix>/...
  std::set<std::string> may_include;  // include prefixes, itself included
};

const std::vector<Module>& Modules() {
  static const std::vector<Module> m = {
      {"runtime", "runtime", {"runtime"}},
      {"terrain_cache", "terrain", {"runtime", "terrain"}},
      {"vehicle", "vehicle", {"runtime", "terrain", "vehicle"}},
      {"render", "render", {"runtime", "terrain", "vehicle", "render"}},
      {"io", "io", {"runtime", "terrain", "vehicle", "io"}},
      {"hmi_bridge", "hmi", {"runtime", "terrain", "vehicle", "io", "hmi"}},
  };
  return m;
}

// Header prefixes of libraries that must stay private to their module
// (ARCHITECTURE.md: Bullet, EGL, GDAL and Cyclone types never appear in a
// public header; yaml-cpp and spdlog are linked privately).
const std::vector<std::string>& PrivateLibraryPrefixes() {
  static const std::vector<std::string> p = {
      "btBulletDynamicsCommon", "btBulletCollisionCommon", "BulletDynamics/", "BulletCollision/",
      "LinearMath/", "Bullet3", "EGL/", "GL/", "GLES2/", "GLES3/", "gdal", "ogr_", "cpl_", "dds/",
      "ddsc/", "yaml-cpp/", "spdlog/"};
  return p;
}

bool IsSource(const fs::path& p) {
  const auto e = p.extension().string();
  return e == ".h" || e == ".hpp" || e == ".cc" || e == ".cpp" || e == ".c";
}

// Returns one line per violation: "FILE:LINE: ...".
std::vector<std::string> CheckTree(const fs::path& root) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^">]+)[">])");
  std::map<std::string, const Module*> by_prefix;
  for (const auto& m : Modules()) by_prefix[m.include_prefix] = &m;
  std::vector<std::string> problems;
  for (const auto& m : Modules()) {
    const fs::path dir = root / m.folder;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (!entry.is_regular_file() || !IsSource(entry.path())) continue;
      const bool is_public = entry.path().string().find("/include/") != std::string::npos;
      std::ifstream in(entry.path());
      std::string line;
      for (int n = 1; std::getline(in, line); ++n) {
        std::smatch match;
        if (!std::regex_search(line, match, kInclude)) continue;
        const std::string inc = match[1];
        const std::string where = fs::relative(entry.path(), root).string() + ":" + std::to_string(n) + ": ";
        if (inc.rfind("selene/", 0) == 0) {
          const std::string target = inc.substr(7, inc.find('/', 7) - 7);
          if (!by_prefix.count(target)) {
            problems.push_back(where + "includes unknown module header " + inc);
          } else if (!m.may_include.count(target)) {
            problems.push_back(where + "module " + m.folder + " must not include " + inc +
                               " (dependencies point left only)");
          }
        } else if (is_public) {
          for (const auto& p : PrivateLibraryPrefixes()) {
            if (inc.rfind(p, 0) == 0) problems.push_back(where + "public header includes private library " + inc);
          }
        }
      }
    }
  }
  return problems;
}

TEST(DependencyDirection, SeleneSourcesFollowTheOneDirection) {
  const auto problems = CheckTree(selene_test::SourceDir());
  for (const auto& p : problems) ADD_FAILURE() << p;
  EXPECT_TRUE(fs::is_directory(fs::path(selene_test::SourceDir()) / "runtime"));
}

// The checker itself must catch violations, or the test above proves nothing.
TEST(DependencyDirection, CheckerFindsViolations) {
  const fs::path root = selene_test::TempDir("tree");
  fs::remove_all(root);
  fs::create_directories(root / "runtime/include/selene/runtime");
  fs::create_directories(root / "render/src");
  fs::create_directories(root / "io/src");
  std::ofstream(root / "runtime/include/selene/runtime/a.h")
      << "#pragma once\n#include \"selene/vehicle/state.h\"\n#include <yaml-cpp/yaml.h>\n";
  std::ofstream(root / "render/src/r.cc") << "#include \"selene/vehicle/state.h\"\n  #  include <selene/io/x.h>\n";
  std::ofstream(root / "io/src/i.cc") << "#include \"selene/vehicle/command.h\"\n#include <ddsc/dds.h>\n";
  const auto problems = CheckTree(root);
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0].rfind("runtime/include/selene/runtime/a.h:2: module runtime must not include", 0), 0u)
      << problems[0];
  EXPECT_EQ(problems[1].rfind("runtime/include/selene/runtime/a.h:3: public header includes private", 0), 0u)
      << problems[1];
  EXPECT_EQ(problems[2].rfind("render/src/r.cc:2: module render must not include selene/io/x.h", 0), 0u)
      << problems[2];
}

}  // namespace
