// Enforces ARCHITECTURE.md's one direction of dependencies from the #include
// lines of every module and of the application's libraries under tools/,
// keeps third-party types out of the modules' public headers, and checks
// that each module links PUBLIC only what its public headers use.
//
//   runtime <- terrain_cache <- vehicle <- render
//   runtime <- io
//   runtime <- hmi_bridge
//   the modules <- report <- session <- sweep;  report <- bench;  cli on top
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <iterator>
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
      {"io", "io", {"runtime", "io"}},
      {"hmi_bridge", "hmi", {"runtime", "hmi"}},
  };
  return m;
}

// The application's libraries (tools/<folder>, included as "<folder>/x.h"):
// the modules they may use and the libraries below them.
struct ToolLibrary {
  std::string folder;
  std::set<std::string> modules;    // selene/<prefix>/...
  std::set<std::string> libraries;  // <folder>/..., itself included
};
const std::vector<ToolLibrary>& ToolLibraries() {
  static const std::set<std::string> all = {"runtime", "terrain", "vehicle", "render", "io", "hmi"};
  static const std::vector<ToolLibrary> t = {
      {"report", {"runtime", "terrain", "io"}, {"report"}},
      {"session", all, {"report", "session"}},
      {"sweep", all, {"report", "session", "sweep"}},
      {"bench", all, {"report", "bench"}},
      {"cli", all, {"report", "session", "cli"}},
  };
  return t;
}

// Header prefixes of libraries that must stay private to their module
// (ARCHITECTURE.md: Bullet, EGL, GDAL and Cyclone types never appear in a
// public header; yaml-cpp and spdlog are linked privately).
const std::vector<std::string>& PrivateLibraryPrefixes() {
  static const std::vector<std::string> p = {
      "btBulletDynamicsCommon", "btBulletCollisionCommon", "BulletDynamics/", "BulletCollision/",
      "LinearMath/", "Bullet3", "EGL/", "GL/", "GLES2/", "GLES3/", "gdal", "ogr_", "cpl_", "dds/",
      "ddsc/", "yaml-cpp/", "spdlog/", "opencv2/", "boost/", "nlohmann/"};
  return p;
}

bool IsSource(const fs::path& p) {
  const auto e = p.extension().string();
  return e == ".h" || e == ".hpp" || e == ".cc" || e == ".cpp" || e == ".c";
}

// Calls fn(included path, "FILE:LINE: ", in a public header) for every
// #include line of the source files under root/dir (none when it is absent).
template <typename Fn>
void ForEachInclude(const fs::path& root, const fs::path& dir, Fn fn) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^">]+)[">])");
  if (!fs::is_directory(root / dir)) return;
  for (const auto& entry : fs::recursive_directory_iterator(root / dir)) {
    if (!entry.is_regular_file() || !IsSource(entry.path())) continue;
    const bool is_public = entry.path().string().find("/include/") != std::string::npos;
    std::ifstream in(entry.path());
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      std::smatch match;
      if (!std::regex_search(line, match, kInclude)) continue;
      fn(match[1].str(), fs::relative(entry.path(), root).string() + ":" + std::to_string(n) + ": ", is_public);
    }
  }
}

// Returns one line per violation: "FILE:LINE: ...".
std::vector<std::string> CheckTree(const fs::path& root) {
  std::map<std::string, const Module*> by_prefix;
  for (const auto& m : Modules()) by_prefix[m.include_prefix] = &m;
  std::vector<std::string> problems;
  for (const auto& m : Modules()) {
    ForEachInclude(root, m.folder, [&](const std::string& inc, const std::string& where, bool is_public) {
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
    });
  }
  std::set<std::string> tool_folders;
  for (const auto& t : ToolLibraries()) tool_folders.insert(t.folder);
  for (const auto& t : ToolLibraries()) {
    ForEachInclude(root, fs::path("tools") / t.folder, [&](const std::string& inc, const std::string& where, bool) {
      const std::string first = inc.substr(0, inc.find('/'));
      if (inc.rfind("selene/", 0) == 0) {
        const std::string target = inc.substr(7, inc.find('/', 7) - 7);
        if (!t.modules.count(target)) problems.push_back(where + "tools/" + t.folder + " must not include " + inc);
      } else if (inc.find('/') != std::string::npos && tool_folders.count(first) && !t.libraries.count(first)) {
        problems.push_back(where + "tools/" + t.folder + " must not include " + inc + " (a library above it)");
      }
    });
  }
  return problems;
}

// The PUBLIC part of each module's target_link_libraries: a selene module
// there must be used by one of the module's public headers, and OpenCV and
// Boost never are (they stay inside the .cc files).
std::vector<std::string> CheckLinks(const fs::path& root) {
  static const std::regex kPublic(R"(PUBLIC\s+([^)]*?)(?:\s+PRIVATE\b|\s+INTERFACE\b|\)))");
  std::vector<std::string> problems;
  for (const auto& m : Modules()) {
    const fs::path cmake = root / m.folder / "CMakeLists.txt";
    if (!fs::exists(cmake)) continue;
    std::ifstream in(cmake);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // what the public headers include
    std::set<std::string> used;
    const fs::path inc_dir = root / m.folder / "include";
    if (fs::is_directory(inc_dir)) {
      for (const auto& e : fs::recursive_directory_iterator(inc_dir)) {
        if (!e.is_regular_file()) continue;
        std::ifstream h(e.path());
        std::string line;
        while (std::getline(h, line)) {
          const auto p = line.find("\"selene/");
          if (p != std::string::npos) used.insert(line.substr(p + 8, line.find('/', p + 8) - p - 8));
        }
      }
    }
    const std::string lib = "selene_" + m.include_prefix;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), kPublic); it != std::sregex_iterator(); ++it) {
      // only the module's own library (selene_<prefix>), not its helpers
      const size_t call = text.rfind("target_link_libraries(", it->position());
      if (call == std::string::npos ||
          (text.compare(call + 22, lib.size() + 1, lib + " ") != 0 &&
           text.compare(call + 22, lib.size() + 1, lib + "\n") != 0))
        continue;
      std::istringstream items((*it)[1].str());
      for (std::string item; items >> item;) {
        const std::string where = fs::relative(cmake, root).string() + ": " + lib + " links " + item + " PUBLIC";
        if (item.rfind("selene::", 0) == 0) {
          if (!used.count(item.substr(8))) problems.push_back(where + " but no public header includes selene/" +
                                                              item.substr(8) + "/");
        } else if (item.find("OpenCV") != std::string::npos || item.rfind("opencv", 0) == 0 ||
                   item.rfind("Boost", 0) == 0) {
          problems.push_back(where + ": keep it PRIVATE (no public header uses it)");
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
  EXPECT_TRUE(fs::is_directory(fs::path(selene_test::SourceDir()) / "tools/session"));
}

TEST(DependencyDirection, ModulesLinkPublicOnlyWhatTheirHeadersUse) {
  for (const auto& p : CheckLinks(selene_test::SourceDir())) ADD_FAILURE() << p;
}

TEST(DependencyDirection, LinkCheckerFindsViolations) {
  const fs::path root = selene_test::TempDir("links");
  fs::create_directories(root / "hmi_bridge/include/selene/hmi");
  std::ofstream(root / "hmi_bridge/include/selene/hmi/a.h") << "#pragma once\n#include \"selene/runtime/log.h\"\n";
  std::ofstream(root / "hmi_bridge/CMakeLists.txt")
      << "target_link_libraries(selene_hmi\n  PUBLIC selene::runtime selene::io ${OpenCV_LIBS}\n  PRIVATE x)\n";
  const auto problems = CheckLinks(root);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("links selene::io PUBLIC but no public header"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("links ${OpenCV_LIBS} PUBLIC"), std::string::npos) << problems[1];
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
  fs::create_directories(root / "tools/report");
  std::ofstream(root / "tools/report/r.cc") << "#include \"session/run.h\"\n#include \"report/plot.h\"\n";
  const auto problems = CheckTree(root);
  ASSERT_EQ(problems.size(), 5u);
  EXPECT_EQ(problems[0].rfind("runtime/include/selene/runtime/a.h:2: module runtime must not include", 0), 0u)
      << problems[0];
  EXPECT_EQ(problems[1].rfind("runtime/include/selene/runtime/a.h:3: public header includes private", 0), 0u)
      << problems[1];
  EXPECT_EQ(problems[2].rfind("render/src/r.cc:2: module render must not include selene/io/x.h", 0), 0u)
      << problems[2];
  // io depends on runtime only
  EXPECT_EQ(problems[3].rfind("io/src/i.cc:1: module io must not include selene/vehicle/command.h", 0), 0u)
      << problems[3];
  EXPECT_EQ(problems[4].rfind("tools/report/r.cc:1: tools/report must not include session/run.h", 0), 0u)
      << problems[4];
}

}  // namespace
