// The run's command sources and its one watchdog (session/command_source.h),
// called directly; and a whole run through the library (session/run.h).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "selene/runtime/check.h"
#include "session/command_source.h"
#include "session/run.h"
#include "support.h"

namespace selene::session {
namespace {

namespace fs = std::filesystem;

SourceCommand At(double now, double arrival, double v = 1.0, double w = 0.1, bool stop = false) {
  SourceCommand c;
  c.now_s = now;
  c.arrival_s = arrival;
  c.cmd = {v, w};
  c.stop = stop;
  return c;
}

TEST(Watchdog, AppliesTheNewestCommandWhileFreshThenStopsOncePerLapse) {
  Watchdog w(0.25);
  // nothing yet: a stop, not counted (the rover never moved)
  LatchedCommand l = w.Latch(At(0.0, -1));
  EXPECT_FALSE(l.fresh);
  EXPECT_EQ(l.age_s, -1);
  EXPECT_EQ(l.cmd.v, 0.0);
  EXPECT_EQ(w.stops(), 0u);
  // fresh up to the timeout, inclusive
  l = w.Latch(At(1.0, 0.9));
  EXPECT_TRUE(l.fresh);
  EXPECT_DOUBLE_EQ(l.cmd.v, 1.0);
  EXPECT_DOUBLE_EQ(l.cmd.w, 0.1);
  EXPECT_NEAR(l.age_s, 0.1, 1e-12);
  EXPECT_TRUE(w.Latch(At(1.15, 0.9)).fresh);
  // past it: zero, one stop however long the silence lasts
  l = w.Latch(At(1.16, 0.9));
  EXPECT_FALSE(l.fresh);
  EXPECT_EQ(l.cmd.v, 0.0);
  EXPECT_EQ(l.cmd.w, 0.0);
  for (double t = 1.2; t < 3; t += 0.01) w.Latch(At(t, 0.9));
  EXPECT_EQ(w.stops(), 1u);
  // a new command, then the source's own stop (a CAN safe stop): a second lapse
  EXPECT_TRUE(w.Latch(At(3.0, 3.0)).fresh);
  EXPECT_FALSE(w.Latch(At(3.01, 3.01, 1.0, 0.1, /*stop=*/true)).fresh);
  EXPECT_EQ(w.stops(), 2u);
  // no timeout: only the source's own stop ends a command
  Watchdog none(std::numeric_limits<double>::infinity());
  EXPECT_TRUE(none.Latch(At(1e6, 0.0)).fresh);
}

TEST(CommandSource, AReplayedTraceFollowsTheSimulatedClock) {
  CommandInputs in;
  in.trace = {{0.0, 0.5, 0.0}, {1.0, 1.0, 0.2}, {2.0, 0.0, 0.0}};
  in.trace_name = "plan.csv";
  in.watchdog_s = 0.25;
  const auto source = MakeCommandSource(in);
  ASSERT_NE(source, nullptr);
  EXPECT_EQ(source->name(), "plan:plan.csv");
  EXPECT_DOUBLE_EQ(source->watchdog_s(), 0.25);
  Watchdog w(source->watchdog_s());
  EXPECT_DOUBLE_EQ(w.Latch(source->Newest(0.0, nullptr)).cmd.v, 0.5);
  EXPECT_DOUBLE_EQ(w.Latch(source->Newest(0.2, nullptr)).cmd.v, 0.5);
  // the first command is 0.3 s old at 0.3 s: past the 0.25 s watchdog
  EXPECT_FALSE(w.Latch(source->Newest(0.3, nullptr)).fresh);
  // a time written in decimals may read a hair after its tick
  const LatchedCommand at1 = w.Latch(source->Newest(1.0 - 1e-7, nullptr));
  EXPECT_TRUE(at1.fresh);
  EXPECT_DOUBLE_EQ(at1.cmd.w, 0.2);
  EXPECT_EQ(w.stops(), 1u);
}

TEST(CommandSource, OneSourcePerRunInAFixedOrder) {
  CommandInputs in;
  in.trace = {{0.0, 0.5, 0.0}};
  in.console = [](double t) { return SourceCommand{{0.3, 0.0}, t, t, false}; };
  EXPECT_EQ(MakeCommandSource(in)->name(), "plan:");  // a replay before the console
  in.trace.clear();
  const auto console = MakeCommandSource(in);
  EXPECT_EQ(console->name(), "console");
  EXPECT_DOUBLE_EQ(console->watchdog_s(), 1.0);
  in.pilot = [](double, const vehicle::RoverState&) { return std::pair{0.7, 0.0}; };
  const auto pilot = MakeCommandSource(in);
  EXPECT_EQ(pilot->name(), "pilot");
  // the pilot needs the rover's state: none, no command
  EXPECT_EQ(pilot->Newest(1.0, nullptr).cmd.v, 0.0);
  vehicle::RoverState rover;
  EXPECT_DOUBLE_EQ(pilot->Newest(1.0, &rover).cmd.v, 0.7);
  EXPECT_EQ(MakeCommandSource(CommandInputs{}), nullptr);
}

TEST(CommandSource, PlanErrorsNameTheFileAndLine) {
  const fs::path dir = selene_test::TempDir("plan");
  std::ofstream(dir / "bad.csv") << "t_s,linear_m_s,yaw_rate_rad_s\n0,0.5,0\n1,oops,0\n";
  try {
    ReadPlan(dir / "bad.csv");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: expected t_s,linear_m_s,yaw_rate_rad_s"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "back.csv") << "0,0.5,0\n2,0.5,0\n1,0,0\n";
  EXPECT_THROW(ReadPlan(dir / "back.csv"), Error);
  std::ofstream(dir / "empty.csv") << "# nothing\n";
  try {
    ReadCommandTrace(dir / "empty.csv");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no velocity commands"), std::string::npos) << e.what();
  }
  // a trace's times count from its first command
  std::ofstream(dir / "late.csv") << "5,0.5,0\n6,0,0\n";
  const auto t = ReadCommandTrace(dir / "late.csv");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t_s, 0.0);
  EXPECT_EQ(t[1].t_s, 1.0);
}

// A whole batch run through the library, no process: the multibody rover
// on flat ground replays a plan through the watchdog, and the report says
// which source drove it and how often the watchdog stopped it.
TEST(SessionRun, APlanDrivesTheRoverThroughTheWatchdog) {
  const fs::path dir = selene_test::TempDir("run");
  {
    // 0.5 m/s at 10 Hz for 2 s, then silence: one watchdog stop
    std::ofstream plan(dir / "plan.csv");
    for (int k = 0; k <= 20; ++k) plan << 0.1 * k << ",0.5,0\n";
  }
  RunOptions run;
  run.scenario = fs::path(selene_test::SourceDir()) / "tests/tools/scenarios/bare_loop.yaml";
  run.overrides = {"rover.model=multibody", "rover.vehicle_file=" + selene_test::SourceDir() + "/vehicle/models/ler.yaml",
                   "rover.command=external", "rover.command_file=" + (dir / "plan.csv").string()};
  run.batch = true;
  run.duration_s = 5;
  run.out_dir = dir / "out";
  ASSERT_EQ(RunScenario(run), 0);
  std::ifstream in(dir / "out/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["commands"]["source"], "plan:" + (dir / "plan.csv").string());
  EXPECT_EQ(j["commands"]["watchdog_stops"], 1);
  EXPECT_EQ(j["replay"]["commands"], 21);
  // about 2.25 s at up to 0.5 m/s (ramped by the controller), then a stop
  EXPECT_GT(j["distance_m"].get<double>(), 0.6);
  EXPECT_LT(j["distance_m"].get<double>(), 1.3);
}

}  // namespace
}  // namespace selene::session
