// SocketCAN end to end, inside a user-mode-linux guest (this kernel has no
// AF_CAN; the guest has vcan): the guest sets up vcan0, starts a real-time
// `selene run` taking its commands from CAN, replays a scripted drive with
// can-utils' canplayer (tests/interop/data/drive.log: heartbeats at 10 Hz,
// an arm at standstill, CMD_VEL at 50 Hz to 0.5 m/s and back to a stop) and
// records the bus with candump. Here, after the guest halts: the rover moved
// as commanded, every frame passed validation, and the telemetry frames came
// at their cycle times.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "selene/io/can.h"

namespace {

namespace fs = std::filesystem;

bool Have(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

TEST(Vcan, CanPlayerDrivesTheRoverAndCandumpSeesTelemetry) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "an AddressSanitizer build of selene cannot run in the user-mode-linux guest (no room for ASan's "
                  "shadow memory in its address space); the Release suite runs this test";
#endif
  if (!Have("linux.uml") || !Have("canplayer") || !Have("candump") || !Have("insmod")) {
    GTEST_SKIP() << "user-mode-linux, can-utils or kmod are missing (tools/setup-deps installs them)";
  }
  const fs::path work = fs::path("/tmp") / ("selene_vcan_" + std::to_string(getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  std::ofstream(work / "s.yaml") << "time: {step_s: 0.01, duration_s: 10}\nloop: {mode: realtime}\n"
                                    "rover: {model: multibody, command: external, vehicle_file: " SELENE_SOURCE_DIR
                                    "/vehicle/models/ler.yaml}\n"
                                    "io: {can: {enabled: true, interface: vcan0, rules_file: rules.yaml}}\n";
  // The guest kernel runs under ptrace and stalls for up to ~100 ms now and
  // then, and canplayer's timing inside it with it: the timing rules, and
  // the rates computed over the sender's timing, are widened here (the
  // validator's own tests hold them to the real values).
  std::ofstream(work / "rules.yaml") << "validation:\n  period_jitter_s: 0.2\n  heartbeat_timeout_s: 1.0\n"
                                        "  max_age_s: 0.5\n  max_accel_m_s2: 20\n  max_jerk_m_s3: 10000\n";
  const std::string modules = "/usr/lib/uml/modules/$(ls /usr/lib/uml/modules | head -n 1)/kernel";
  std::ofstream(work / "init.sh")
      << "#!/bin/sh\n"
         "export PATH=/usr/sbin:/usr/bin:/sbin:/bin\n"
         "mount -t proc proc /proc; mount -t sysfs sys /sys\n"
         "M=" << modules << "\n"
         "insmod $M/net/can/can.ko; insmod $M/net/can/can-raw.ko\n"
         "insmod $M/drivers/net/can/dev/can-dev.ko; insmod $M/drivers/net/can/vcan.ko\n"
         "ip link add dev vcan0 type vcan && ip link set up vcan0\n"
         "cd " << work.string() << "\n"
         "candump -L vcan0 > dump.log 2> candump.err &\n"
         "DUMP=$!\n"
         SELENE_BINARY " run s.yaml --out out > selene.log 2>&1 &\n"
         "SIM=$!\n"
         "for i in $(seq 300); do grep -q 'CAN: vcan0' selene.log && break; sleep 0.1; done\n"
         "canplayer -I " SELENE_SOURCE_DIR "/tests/interop/data/drive.log > canplayer.log 2>&1\n"
         "wait $SIM; echo $? > selene.rc\n"
         "kill $DUMP\n"
         "echo guest-done > done\n"
         "halt -f\n";
  fs::permissions(work / "init.sh", fs::perms::owner_all);
  const std::string cmd = "timeout 180 linux.uml mem=384M root=/dev/root rootfstype=hostfs rootflags=/ rw init=" +
                          (work / "init.sh").string() + " con=null con0=null,fd:1 > " + (work / "uml.log").string() +
                          " 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(fs::exists(work / "done")) << "the guest did not finish (rc " << rc << "); see " << work / "uml.log";
  std::ifstream rcin(work / "selene.rc");
  int selene_rc = -1;
  rcin >> selene_rc;
  std::ifstream sl(work / "selene.log");
  const std::string selene_log((std::istreambuf_iterator<char>(sl)), std::istreambuf_iterator<char>());
  ASSERT_EQ(selene_rc, 0) << selene_log;
  std::ifstream rj(work / "out/report.json");
  const auto j = nlohmann::json::parse(rj);
  std::printf("vcan: %d frames in, %d violations, %d telemetry frames out; distance %.2f m\n",
              j["can"]["frames_received"].get<int>(), j["can"]["violations"].get<int>(), j["can"]["sent"].get<int>(),
              j["distance_m"].get<double>());
  const auto& lat = j["can"]["arrival_to_application_us"];
  std::printf("vcan: frame arrival to the tick that takes it: p50 %.0f us, p99 %.0f us, max %.0f us (tick 10 ms)\n",
              lat["p50"].get<double>(), lat["p99"].get<double>(), lat["max"].get<double>());
  EXPECT_GT(j["can"]["frames_received"].get<int>(), 300);  // the script's 361 frames (and our own echo)
  // the one violation: the controller falls silent when the script ends,
  // before the run does, and the heartbeat timeout brings the safe stop
  EXPECT_EQ(j["can"]["by_rule"]["heartbeat"], 1) << selene_log;
  EXPECT_EQ(j["can"]["violations"], 1) << selene_log;
  EXPECT_EQ(j["can"]["send_failed"], 0);
  // 0.5 m/s for 2 s plus two 1 s ramps: 2 m, with the controller's own limits
  EXPECT_GT(j["distance_m"].get<double>(), 1.3);
  EXPECT_LT(j["distance_m"].get<double>(), 2.6);
  // candump saw the telemetry: MOTION every 20 ms, BATTERY every 100 ms
  std::ifstream dump(work / "dump.log");
  std::string line, err;
  std::map<uint32_t, std::vector<double>> times;
  while (std::getline(dump, line)) {
    const auto f = selene::io::ParseCandumpLine(line, &err);
    if (f) times[f->id].push_back(f->timestamp_s);
  }
  for (const auto& [id, period] : std::map<uint32_t, double>{{selene::io::kCanMotion, 0.02},
                                                              {selene::io::kCanPoseIncrement, 0.02},
                                                              {selene::io::kCanBattery, 0.1},
                                                              {selene::io::kCanValidationStatus, 0.1}}) {
    const auto& t = times[id];
    ASSERT_GT(t.size(), 20u) << std::hex << id;
    std::vector<double> d;
    for (size_t k = 1; k < t.size(); ++k) d.push_back(t[k] - t[k - 1]);
    std::sort(d.begin(), d.end());
    const double median = d[d.size() / 2];
    std::printf("  0x%03X: %zu frames, median interval %.1f ms (cycle %.0f ms)\n", id, t.size(), median * 1e3,
                period * 1e3);
    EXPECT_NEAR(median, period, 0.2 * period) << std::hex << id;
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(work);
}

}  // namespace
