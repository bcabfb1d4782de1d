#include "selene/runtime/data_dir.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "support.h"

namespace selene {
namespace {

namespace fs = std::filesystem;

// Sets (or unsets) SELENE_DATA_DIR for one test and puts back what was there.
class DataDirEnv {
 public:
  explicit DataDirEnv(const std::optional<std::string>& value) {
    if (const char* old = std::getenv("SELENE_DATA_DIR")) old_ = old;
    if (value) {
      setenv("SELENE_DATA_DIR", value->c_str(), 1);
    } else {
      unsetenv("SELENE_DATA_DIR");
    }
  }
  ~DataDirEnv() {
    if (old_) {
      setenv("SELENE_DATA_DIR", old_->c_str(), 1);
    } else {
      unsetenv("SELENE_DATA_DIR");
    }
  }
  DataDirEnv(const DataDirEnv&) = delete;
  DataDirEnv& operator=(const DataDirEnv&) = delete;

 private:
  std::optional<std::string> old_;
};

std::string ErrorOf(const std::string& relative) {
  try {
    DataFile(relative);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// The test binary sits at the top of the build tree beside selene: it finds
// the build tree's share/selene, whose folders are the source's own.
TEST(DataDir, BuildTreeLinksTheSourceDataFolders) {
  DataDirEnv env(std::nullopt);
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  EXPECT_EQ(DataDir(), exe_dir / "share" / "selene");
  const fs::path src = selene_test::SourceDir();
  for (const char* f : {"vehicle/models/ler.yaml", "hmi_bridge/web/index.html", "hmi_bridge/config/console_rules.yaml",
                        "io/can/rules.yaml", "io/can/selene.dbc", "io/config/cyclonedds-loopback.xml",
                        "render/data/photometry.json", "terrain_cache/soils/reference_sets.json",
                        "tools/scenarios/default.yaml", "tools/scenarios/sweeps/south_pole_power_mc.yaml"}) {
    const fs::path p = DataFile(f);
    EXPECT_TRUE(fs::equivalent(p, src / f)) << p << " is not " << src / f;
  }
  // a scenario's relative vehicle path resolves inside the data folder
  EXPECT_TRUE(fs::exists(DataFile("tools/scenarios") / "../../vehicle/models/ler.yaml"));
}

TEST(DataDir, EnvironmentVariableComesFirst) {
  const fs::path dir = selene_test::TempDir("data");
  fs::create_directories(dir / "vehicle/models");
  std::ofstream(dir / "vehicle/models/ler.yaml") << "# not the shipped one\n";
  DataDirEnv env(dir.string());
  EXPECT_EQ(DataDir(), dir);
  EXPECT_EQ(DataFile("vehicle/models/ler.yaml"), dir / "vehicle/models/ler.yaml");
}

TEST(DataDir, MissingFileNamesItAndTheVariable) {
  const fs::path dir = selene_test::TempDir("empty");
  DataDirEnv env(dir.string());
  const std::string e = ErrorOf("vehicle/models/ler.yaml");
  EXPECT_NE(e.find((dir / "vehicle/models/ler.yaml").string() + ": missing from Selene's data folder"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("set SELENE_DATA_DIR"), std::string::npos) << e;
}

TEST(DataDir, VariableThatIsNoFolderIsAnError) {
  const fs::path missing = selene_test::TempPath("no-such-folder");
  DataDirEnv env(missing.string());
  const std::string e = ErrorOf("vehicle/models/ler.yaml");
  EXPECT_NE(e.find("SELENE_DATA_DIR=" + missing.string() + ": not a folder"), std::string::npos) << e;
}

TEST(DataDir, EmptyVariableMeansUnset) {
  DataDirEnv env{std::string()};
  EXPECT_EQ(DataDir(), fs::read_symlink("/proc/self/exe").parent_path() / "share" / "selene");
}

}  // namespace
}  // namespace selene
