// The test scenario builder (tests/support/scenario.h): the YAML it writes,
// read back through the scenario schema as `selene run` reads it.
#include "scenario.h"

#include <fstream>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"
#include "session/scenario_schema.h"
#include "support.h"

namespace selene_test {
namespace {

TEST(ScenarioBuilder, WritesNestedBlocksInTheOrderKeysWereFirstSet) {
  const std::string yaml = Scenario()
                               .Time(0.01, 90)
                               .Batch()
                               .Set("io.dds.enabled", true)
                               .Set("io.dds.domain_id", 7)
                               .Set("time.duration_s", 12.5)  // again: keeps its place
                               .Set("name", "a: b # c")
                               .Yaml();
  EXPECT_EQ(yaml,
            "time:\n  step_s: 0.01\n  duration_s: 12.5\nloop:\n  mode: batch\n"
            "io:\n  dds:\n    enabled: true\n    domain_id: 7\nname: \"a: b # c\"\n");
  EXPECT_THROW(Scenario().Set("time.step_s", 0.1).Set("time.step_s.x", 1), std::invalid_argument);
  EXPECT_THROW(Scenario().Set("time..step_s", 0.1), std::invalid_argument);
}

TEST(ScenarioBuilder, SeleneReadsBackWhatWasSet) {
  const std::filesystem::path dir = TempDir("scenario");
  std::ofstream(dir / "w.csv") << "x_m,y_m\n10,0\n";
  const std::filesystem::path file = Scenario()
                                         .Time(0.1, 600)
                                         .Epoch("2021-03-21T18:08:00Z")
                                         .Batch()
                                         .Site(-89.45, 222)
                                         .Waypoints("w.csv", 1.5)
                                         .Multibody(LerVehicle())
                                         .ExternalCommand()
                                         .Set("name", "12")  // a string that looks like a number
                                         .Set("description", "")
                                         .Set("power.enabled", true)
                                         .Write(dir / "s.yaml");
  const selene::Config c = selene::session::LoadScenario(file);
  EXPECT_EQ(c.GetDouble("time.step_s"), 0.1);  // the shortest form reads back exactly
  EXPECT_EQ(c.GetDouble("time.duration_s"), 600);
  EXPECT_EQ(c.GetUtcTaiNs("time.epoch_utc"), selene::ParseUtcIso8601("2021-03-21T18:08:00Z"));
  EXPECT_EQ(c.GetString("loop.mode"), "batch");
  EXPECT_EQ(c.GetDouble("site.lat_deg"), -89.45);
  EXPECT_EQ(c.GetPath("traverse.waypoints_file"), dir / "w.csv");  // relative to the scenario's folder
  EXPECT_EQ(c.GetDouble("traverse.speed_m_s"), 1.5);
  EXPECT_EQ(c.GetString("rover.model"), "multibody");
  EXPECT_EQ(c.GetPath("rover.vehicle_file"), LerVehicle());
  EXPECT_EQ(c.GetString("rover.command"), "external");
  EXPECT_EQ(c.GetString("name"), "12");
  EXPECT_EQ(c.GetString("description"), "");
  EXPECT_TRUE(c.GetBool("power.enabled"));
  // nothing is checked by the builder: selene names a bad key
  const std::filesystem::path bad = Scenario().Set("time.duraton_s", 1).Write(dir / "bad.yaml");
  try {
    selene::session::LoadScenario(bad);
    ADD_FAILURE() << "a bad key was read";
  } catch (const selene::Error& e) {
    EXPECT_NE(std::string(e.what()).find("time.duraton_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace selene_test
