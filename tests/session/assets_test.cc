#include "session/assets.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenario.h"
#include "session/run.h"
#include "session/scenario_schema.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::session {
namespace {

namespace fs = std::filesystem;

// A flat-ground multibody scenario with the given assets list (YAML lines
// under `assets:`), written to dir/s.yaml.
fs::path AssetsScenario(const fs::path& dir, const std::string& assets, const std::string& extra = "") {
  std::ofstream(dir / "east.csv") << "x_m,y_m\n20,0\n";
  std::ofstream(dir / "north.csv") << "x_m,y_m\n0,25\n";
  const std::string yaml = selene_test::Scenario()
                               .Time(0.01, 12)
                               .Batch()
                               .Multibody(selene_test::LerVehicle())
                               .Set("traverse.speed_m_s", 1.0)
                               .Set("comms.enabled", true)
                               .Yaml() +
                           extra + "assets:\n" + assets;
  std::ofstream(dir / "s.yaml") << yaml;
  return dir / "s.yaml";
}

std::string AssetsError(const fs::path& scenario) {
  try {
    const Config c = LoadScenario(scenario);
    AssetsFromConfig(c, vehicle::MissionParamsFromConfig(c));
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Assets, AListOfRoversHabitatAndMastIsRead) {
  const fs::path dir = selene_test::TempDir("read");
  const fs::path s = AssetsScenario(dir,
                                    "  - {name: hab, type: habitat, x_m: -10}\n"
                                    "  - {name: rover1, x_m: 0, y_m: 0, waypoints_file: east.csv, relay: true}\n"
                                    "  - {name: rover2, x_m: 0, y_m: 8, yaw_deg: 90, waypoints_file: north.csv, "
                                    "via: 'rover1, mast1', namespace: r2}\n"
                                    "  - {name: mast1, type: mast, x_m: 30, y_m: 30, antenna_height_m: 12}\n");
  const Config c = LoadScenario(s);
  const std::vector<AssetSpec> a = AssetsFromConfig(c, vehicle::MissionParamsFromConfig(c));
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[0].kind, AssetKind::kHabitat);
  EXPECT_DOUBLE_EQ(a[0].radius_m, 2.5);
  EXPECT_EQ(a[1].ns, "rover1");
  EXPECT_EQ(a[1].drive, AssetDrive::kWaypoints);
  EXPECT_TRUE(a[1].relay);
  EXPECT_EQ(a[2].ns, "r2");
  EXPECT_EQ(a[2].via, (std::vector<std::string>{"rover1", "mast1"}));
  EXPECT_NEAR(a[2].yaw_rad, M_PI / 2, 1e-12);
  EXPECT_TRUE(a[3].relay);  // a mast always relays
  EXPECT_DOUBLE_EQ(a[3].antenna_height_m, 12);
  EXPECT_EQ(a[1].item, "assets[1]");
  // a scenario without assets has none
  const Config none = LoadScenario(fs::path(selene_test::SourceDir()) / "tools/scenarios/default.yaml");
  EXPECT_TRUE(AssetsFromConfig(none, vehicle::MissionParamsFromConfig(none)).empty());
}

TEST(Assets, BadListsAreOneClearErrorEach) {
  const fs::path dir = selene_test::TempDir("bad");
  const auto error = [&](const std::string& assets, const std::string& extra = "") {
    return AssetsError(AssetsScenario(dir, assets, extra));
  };
  const std::string r1 = "  - {name: rover1, x_m: 0, waypoints_file: east.csv}\n";
  // two assets with one namespace
  std::string e = error(r1 + "  - {name: rover2, x_m: 10, namespace: rover1}\n");
  EXPECT_NE(e.find("assets[1] 'rover2'"), std::string::npos) << e;
  EXPECT_NE(e.find("DDS namespace 'rover1' is also assets[0] 'rover1'"), std::string::npos) << e;
  // two with one CAN interface
  e = error("  - {name: rover1, x_m: 0, can_interface: vcan0}\n  - {name: rover2, x_m: 10, can_interface: vcan0}\n",
            "io:\n  can:\n    enabled: true\n");
  EXPECT_NE(e.find("CAN interface 'vcan0' is also assets[0] 'rover1'"), std::string::npos) << e;
  // one placed inside another (the LER's footprint is several metres across)
  e = error(r1 + "  - {name: hab, type: habitat, x_m: 2, y_m: 1}\n");
  EXPECT_NE(e.find("assets[1] 'hab': placed at (2, 1) inside assets[0] 'rover1'"), std::string::npos) << e;
  // a relay that names an unknown asset, with the nearest name
  e = error(r1 + "  - {name: rover2, x_m: 0, y_m: 10, via: rovr1}\n");
  EXPECT_NE(e.find("key 'via': relay 'rovr1' is no asset of this scenario; did you mean"), std::string::npos) << e;
  e = error(r1 + "  - {name: rover2, x_m: 0, y_m: 10, via: rover1}\n");
  EXPECT_NE(e.find("'rover1' is no relay"), std::string::npos) << e;
  // the same name twice
  e = error(r1 + "  - {name: rover1, x_m: 0, y_m: 10, namespace: other}\n");
  EXPECT_NE(e.find("the name 'rover1' is taken by assets[0]"), std::string::npos) << e;
  // an item's unknown key and a wrong type name the item and its line
  e = error(r1 + "  - {name: rover2, x_m: 0, y_m: 10, wayponts_file: east.csv}\n");
  EXPECT_NE(e.find("s.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'assets[1].wayponts_file'; did you mean 'waypoints_file'?"), std::string::npos) << e;
  e = error("  - {name: rover1, x_m: east}\n");
  EXPECT_NE(e.find("key 'assets[0].x_m': expected a number (m), got 'east'"), std::string::npos) << e;
  // a habitat with a rover's key
  e = error(r1 + "  - {name: hab, type: habitat, x_m: -20, waypoints_file: east.csv}\n");
  EXPECT_NE(e.find("key 'waypoints_file' is a rover's; this asset is a habitat"), std::string::npos) << e;
  // not a list
  e = AssetsError(AssetsScenario(dir, "  rover1: {x_m: 0}\n"));
  EXPECT_NE(e.find("'assets' is a list"), std::string::npos) << e;
}

// The report's figures and the rovers' series of a run.
struct AssetsRunResult {
  nlohmann::json report;
  std::string series1, series2, links;
};

AssetsRunResult RunTwoRovers(const fs::path& dir, int threads = 0) {
  const fs::path s = AssetsScenario(dir,
                                    "  - {name: hab, type: habitat, x_m: -10}\n"
                                    "  - {name: rover1, x_m: 0, y_m: 0, waypoints_file: east.csv, relay: true}\n"
                                    "  - {name: rover2, x_m: 0, y_m: 10, yaw_deg: 90, waypoints_file: north.csv}\n"
                                    "  - {name: parked, x_m: -10, y_m: 20}\n");
  RunOptions run;
  run.scenario = s;
  run.out_dir = dir / "out";
  run.overrides = {"loop.rover_threads=" + std::to_string(threads)};
  EXPECT_EQ(RunScenario(run), 0);
  const auto read = [](const fs::path& f) {
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  AssetsRunResult r;
  std::ifstream in(dir / "out/report.json");
  r.report = nlohmann::json::parse(in);
  r.series1 = read(dir / "out/rover1/series.csv");
  r.series2 = read(dir / "out/rover2/series.csv");
  r.links = read(dir / "out/links.csv");
  return r;
}

TEST(AssetsRun, OneLoopStepsEveryRoverByItsOwnRouteTheSameBitsEachRun) {
  // one thread for all the rovers, then one thread each: the same bits
  const AssetsRunResult a = RunTwoRovers(selene_test::TempDir("a"), 1);
  const AssetsRunResult b = RunTwoRovers(selene_test::TempDir("b"), 3);
  EXPECT_EQ(a.report["rover_threads"], 1);
  EXPECT_EQ(b.report["rover_threads"], 3);
  const nlohmann::json& as = a.report["assets"];
  ASSERT_EQ(as.size(), 4u);
  EXPECT_EQ(a.report["rovers"], 3);
  // rover1 drove east, rover2 north (turning from its heading), the third stood
  const auto& r1 = as[1]["final_position_m"];
  const auto& r2 = as[2]["final_position_m"];
  EXPECT_GT(r1[0].get<double>(), 8);
  EXPECT_LT(std::abs(r1[1].get<double>()), 1.5);
  EXPECT_GT(r2[1].get<double>(), 16);
  EXPECT_LT(std::abs(r2[0].get<double>()), 1.5);
  EXPECT_LT(as[3]["distance_m"].get<double>(), 0.05);
  EXPECT_EQ(as[3]["drive"], "parked");
  EXPECT_NEAR(a.report["distance_m"].get<double>(),
              as[1]["distance_m"].get<double>() + as[2]["distance_m"].get<double>() + as[3]["distance_m"].get<double>(),
              1e-9);
  // on flat ground every rover sees the base the whole run
  EXPECT_EQ(as[1]["link"]["none_s"], 0.0);
  EXPECT_EQ(as[2]["link"]["relayed_s"], 0.0);
  EXPECT_EQ(as[2]["link"]["intervals"][0]["route"], "rover2 > hab");
  // the same bits again
  EXPECT_FALSE(a.series1.empty());
  EXPECT_EQ(a.series1, b.series1);
  EXPECT_EQ(a.series2, b.series2);
  EXPECT_EQ(a.links, b.links);
  EXPECT_EQ(a.report["assets"][1]["final_position_m"], b.report["assets"][1]["final_position_m"]);
  EXPECT_EQ(a.report["assets"][2]["final_position_m"], b.report["assets"][2]["final_position_m"]);
}

}  // namespace
}  // namespace selene::session
