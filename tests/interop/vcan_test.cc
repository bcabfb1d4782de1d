// SocketCAN end to end, inside a user-mode-linux guest (this kernel has no
// AF_CAN; the guest has vcan): the guest sets up vcan0 and runs a script
// with a real-time `selene run` taking its commands from CAN.
//
// A drive: can-utils' canplayer replays a scripted drive
// (tests/interop/data/drive.log: heartbeats at 10 Hz, an arm at standstill,
// CMD_VEL at 50 Hz to 0.5 m/s and back to a stop) and candump records the
// bus. Here, after the guest halts: the rover moved as commanded, every
// frame passed validation, and the telemetry frames came at their cycle
// times.
//
// A flood: `selene can flood` saturates two buses for 3 s at the full
// 1 Mbit/s frame rate with the stress mix, each into a run of its own, one
// with a receive buffer that holds the flood and one with a buffer of a few
// frames. Every frame sent is received or counted as dropped by the kernel,
// every frame received is counted under its reason, and the loops run all
// their ticks.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "selene/io/can.h"
#include "selene/io/can_flood.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;

bool Have(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

// Why the guest cannot run here, or empty.
std::string WhyNoGuest() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return "a sanitizer build of selene cannot run in the user-mode-linux guest (no room for the sanitizer's shadow "
         "memory in the guest's address space); the Release suite runs this test";
#endif
  if (!Have("linux.uml") || !Have("canplayer") || !Have("candump") || !Have("insmod"))
    return "user-mode-linux, can-utils or kmod are missing (tools/setup-deps installs them)";
  return {};
}

fs::path WorkDir(const std::string& name) {
  const fs::path work = fs::path("/tmp") / ("selene_vcan_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  return work;
}

// Boots the guest: vcan0 up, then `script` in `work` (a host folder, seen
// through hostfs), then halt. Returns the host's exit status of the guest;
// the script's end is marked by the file `done`.
int RunGuest(const fs::path& work, const std::string& script) {
  const std::string modules = "/usr/lib/uml/modules/$(ls /usr/lib/uml/modules | head -n 1)/kernel";
  std::ofstream(work / "init.sh") << "#!/bin/sh\n"
                                     "export PATH=/usr/sbin:/usr/bin:/sbin:/bin\n"
                                     "mount -t proc proc /proc; mount -t sysfs sys /sys\n"
                                     "M=" << modules << "\n"
                                     "insmod $M/net/can/can.ko; insmod $M/net/can/can-raw.ko\n"
                                     "insmod $M/drivers/net/can/dev/can-dev.ko; insmod $M/drivers/net/can/vcan.ko\n"
                                     "ip link add dev vcan0 type vcan && ip link set up vcan0\n"
                                     "cd " << work.string() << "\n"
                                  << script << "echo guest-done > done\nhalt -f\n";
  fs::permissions(work / "init.sh", fs::perms::owner_all);
  const std::string cmd = "timeout 180 linux.uml mem=384M root=/dev/root rootfstype=hostfs rootflags=/ rw init=" +
                          (work / "init.sh").string() + " con=null con0=null,fd:1 > " + (work / "uml.log").string() +
                          " 2>&1";
  return std::system(cmd.c_str());
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(Vcan, CanPlayerDrivesTheRoverAndCandumpSeesTelemetry) {
  if (const std::string why = WhyNoGuest(); !why.empty()) GTEST_SKIP() << why;
  const fs::path work = WorkDir("drive");
  std::ofstream(work / "s.yaml") << "time: {step_s: 0.01, duration_s: 10}\nloop: {mode: realtime}\n"
                                    "rover: {model: multibody, command: external, vehicle_file: " + selene_test::SourceDir() +
                                    "/vehicle/models/ler.yaml}\n"
                                    "io: {can: {enabled: true, interface: vcan0, rules_file: rules.yaml}}\n";
  // The guest kernel runs under ptrace and stalls for up to ~100 ms now and
  // then, and canplayer's timing inside it with it: the timing rules, and
  // the rates computed over the sender's timing, are widened here (the
  // validator's own tests hold them to the real values).
  std::ofstream(work / "rules.yaml") << "validation:\n  period_jitter_s: 0.2\n  heartbeat_timeout_s: 1.0\n"
                                        "  max_age_s: 0.5\n  max_accel_m_s2: 20\n  max_jerk_m_s3: 10000\n";
  const int rc = RunGuest(work,
                          "candump -L vcan0 > dump.log 2> candump.err &\n"
                          "DUMP=$!\n" +
                          selene_test::SeleneBinary() + " run s.yaml --out out > selene.log 2>&1 &\n"
                          "SIM=$!\n"
                          "for i in $(seq 300); do grep -q 'CAN: vcan0' selene.log && break; sleep 0.1; done\n"
                          "canplayer -I " + selene_test::SourceDir() + "/tests/interop/data/drive.log > canplayer.log 2>&1\n"
                          "wait $SIM; echo $? > selene.rc\n"
                          "kill $DUMP\n");
  ASSERT_TRUE(fs::exists(work / "done")) << "the guest did not finish (rc " << rc << "); see " << work / "uml.log";
  std::ifstream rcin(work / "selene.rc");
  int selene_rc = -1;
  rcin >> selene_rc;
  const std::string selene_log = ReadText(work / "selene.log");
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

// The kernel's backlog drops (the second column of /proc/net/softnet_stat,
// hex, summed over CPUs): frames lost on the way to every socket, before
// any receive queue.
uint64_t BacklogDrops(const fs::path& softnet_stat) {
  std::ifstream in(softnet_stat);
  std::string line;
  uint64_t sum = 0;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    std::string processed, dropped;
    if (is >> processed >> dropped) sum += std::stoull(dropped, nullptr, 16);
  }
  return sum;
}

// A saturated bus for 3 s (io/include/selene/io/can_flood.h has the
// frame-length arithmetic behind 9000 frames/s) with the stress mix, into a
// real-time run. vcan has no bus to lose frames on: a frame sent reaches
// each receiving socket's queue unless the queue is full (the socket's drop
// count, SO_RXQ_OVFL) or the kernel's per-CPU backlog is (softnet_stat,
// which can_send's loopback goes through; it stays empty here because Linux
// 6.1's netif_rx runs the receive softirq before returning to the sender).
// Error frames can be sent from user space on vcan (Linux 6.1 does not
// refuse CAN_ERR_FLAG from a raw socket), so they are in the mix.
TEST(Vcan, FloodAtTheFullBusRateIsCountedAndTheLoopKeepsItsRate) {
  if (const std::string why = WhyNoGuest(); !why.empty()) GTEST_SKIP() << why;
  const fs::path work = WorkDir("flood");
  constexpr double kRunS = 6, kStepS = 0.01, kFloodS = 3;
  std::ofstream(work / "s.yaml") << "time: {step_s: " << kStepS << ", duration_s: " << kRunS
                                 << "}\nloop: {mode: realtime}\n"
                                    "rover: {model: multibody, command: external, vehicle_file: " + selene_test::SourceDir() +
                                    "/vehicle/models/ler.yaml}\n"
                                    "io: {can: {enabled: true, interface: vcan0, rules_file: rules.yaml}}\n";
  // Exact counts need rules whose outcome does not hang on the guest's
  // stalls (up to ~100 ms): every command interval breaks a 10 s period
  // with no tolerance, and nothing is stale within 10 s. The future rule
  // keeps its 5 ms: the run reads the clock after each batch has arrived.
  std::ofstream(work / "rules.yaml") << "validation:\n  cmd_period_s: 10\n  period_jitter_s: 0\n  max_age_s: 10\n";
  // Two runs side by side, each on its own bus, both flooded at once: on
  // vcan0 into 8 MiB of receive buffer (16 MiB as the kernel counts it,
  // ~2.4 s of the flood), on vcan1 into 4 KiB, a handful of frames, so that
  // most of that flood is dropped. (Side by side, since each start of
  // selene takes the guest 3-5 s.)
  const std::vector<std::pair<int, std::string>> runs = {{8192, "vcan0"}, {4, "vcan1"}};
  std::string script = "ip link add dev vcan1 type vcan && ip link set up vcan1\n"
                       "cat /proc/net/softnet_stat > softnet_before\n";
  for (const auto& [kb, bus] : runs) {
    const std::string b = std::to_string(kb);
    script += selene_test::SeleneBinary() + " run s.yaml --out out_" + b + " --set io.can.receive_buffer_kb=" + b +
              " --set io.can.interface=" + bus + " > selene_" + b + ".log 2>&1 &\necho $! > sim_" + b + "\n";
  }
  // each flood as soon as its own run is up (the CAN line comes just before
  // the loop starts); the run lasts 3 s longer than its flood, time for the
  // sender to start and for the last frames to be read
  for (const auto& [kb, bus] : runs) {
    const std::string b = std::to_string(kb);
    script += "(for i in $(seq 300); do grep -q 'CAN: " + bus + "' selene_" + b + ".log && break; sleep 0.1; done\n" +
              selene_test::CanFloodBinary() + " --iface " + bus + " --seconds " + std::to_string(kFloodS) + " > flood_" + b +
              ".json 2> flood_" + b + ".err\n[ -e out_" + b + "/report.json ] || echo 1 > overlap_" + b +
              ") &\necho $! > flood_pid_" + b + "\n";
  }
  for (const auto& [kb, bus] : runs) script += "wait $(cat flood_pid_" + std::to_string(kb) + ")\n";
  for (const auto& [kb, bus] : runs) {
    const std::string b = std::to_string(kb);
    script += "wait $(cat sim_" + b + "); echo $? > selene_" + b + ".rc\n";
  }
  script += "cat /proc/net/softnet_stat > softnet_after\n";
  const int rc = RunGuest(work, script);
  ASSERT_TRUE(fs::exists(work / "done")) << "the guest did not finish (rc " << rc << "); see " << work / "uml.log";
  // frames lost before any socket's queue, on either bus
  const uint64_t backlog = BacklogDrops(work / "softnet_after") - BacklogDrops(work / "softnet_before");
  EXPECT_EQ(backlog, 0u);
  for (const auto& [kb, bus] : runs) {
    SCOPED_TRACE(bus + ", receive buffer " + std::to_string(kb) + " KiB");
    const std::string b = std::to_string(kb);
    const std::string selene_log = ReadText(work / ("selene_" + b + ".log"));
    ASSERT_EQ(ReadText(work / ("selene_" + b + ".rc")), "0\n") << selene_log;
    ASSERT_TRUE(fs::exists(work / ("overlap_" + b))) << "the run ended before the flood did (its report was there)";
    const std::string flood_text = ReadText(work / ("flood_" + b + ".json"));
    ASSERT_FALSE(flood_text.empty()) << ReadText(work / ("flood_" + b + ".err"));
    const auto flood = nlohmann::json::parse(flood_text);
    const auto j = nlohmann::json::parse(ReadText(work / ("out_" + b + "/report.json")));
    const auto& can = j["can"];
    const auto sent = flood["sent"].get<uint64_t>();
    const auto received = can["frames_received"].get<uint64_t>();
    const auto dropped = can["kernel_dropped"].get<uint64_t>();
    const auto& kind = flood["by_kind"];
    const auto& reason = can["rejected_by_reason"];
    const auto& rule = can["by_rule"];
    std::printf("flood on %s into %s KiB: %lu frames sent in %.2f s (%.0f frames/s, %lu system calls, %lu refused); "
                "received %lu, dropped by the kernel %lu (backlog %lu); decoded %lu, rejected %lu: error_frame %lu, "
                "unknown_id %lu, dlc %lu, checksum %lu, range %lu, stale %lu, future %lu; flagged: counter %lu, "
                "period %lu\n",
                bus.c_str(), b.c_str(), sent, flood["wall_s"].get<double>(), flood["rate_achieved_hz"].get<double>(),
                flood["system_calls"].get<uint64_t>(), flood["refused"].get<uint64_t>(), received, dropped, backlog,
                can["decoded"].get<uint64_t>(), can["rejected"].get<uint64_t>(), reason["error_frame"].get<uint64_t>(),
                reason["unknown_id"].get<uint64_t>(), reason["dlc"].get<uint64_t>(), reason["checksum"].get<uint64_t>(),
                reason["range"].get<uint64_t>(), reason["stale"].get<uint64_t>(), reason["future"].get<uint64_t>(),
                rule["counter"].get<uint64_t>(), rule["period"].get<uint64_t>());
    const auto& jit = j["loop_jitter_us"];
    std::printf("  loop: %ld ticks of %ld for %.2f s simulated in %.2f s wall; %ld deadline misses; jitter p50 %.0f "
                "us, p99 %.0f us, max %.0f us; telemetry sent %lu, failed %lu\n",
                j["ticks"].get<int64_t>(), static_cast<int64_t>(std::lround(kRunS / kStepS)),
                j["sim_time_s"].get<double>(), j["wall_time_s"].get<double>(), j["deadline_misses"].get<int64_t>(),
                jit["p50"].get<double>(), jit["p99"].get<double>(), jit["max"].get<double>(),
                can["sent"].get<uint64_t>(), can["send_failed"].get<uint64_t>());
    // the whole flood went out, and all of it is accounted for
    EXPECT_EQ(sent, static_cast<uint64_t>(std::lround(selene::io::kCanFullBusFramesPerS * kFloodS)));
    EXPECT_EQ(sent, received + dropped + backlog);
    // every frame received was validated, and decoded or rejected for one reason
    EXPECT_EQ(can["frames_validated"].get<uint64_t>(), received);
    uint64_t rejected = 0;
    for (const auto& [name, n] : reason.items()) rejected += n.get<uint64_t>();
    EXPECT_EQ(can["rejected"].get<uint64_t>(), rejected);
    EXPECT_EQ(received, can["decoded"].get<uint64_t>() + rejected);
    EXPECT_EQ(reason["stale"], 0);
    EXPECT_EQ(reason["future"], 0);
    const std::map<std::string, std::string> drop_reason = {{"error_frame", "error_frame"},
                                                            {"unknown_id", "unknown_id"},
                                                            {"wrong_dlc", "dlc"},
                                                            {"bad_checksum", "checksum"},
                                                            {"out_of_range", "range"}};
    if (bus == "vcan0") {
      // nothing lost: each kind exactly under its reason
      EXPECT_EQ(dropped, 0u);
      for (const auto& [k, r] : drop_reason) EXPECT_EQ(reason[r], kind[k]) << k;
      const auto commands = kind["valid"].get<uint64_t>() + kind["bad_counter"].get<uint64_t>();
      EXPECT_EQ(can["decoded"].get<uint64_t>(), commands);
      EXPECT_EQ(rule["counter"], kind["bad_counter"]);
      EXPECT_EQ(rule["period"].get<uint64_t>(), commands - 1);
    } else {
      // some of it lost, and counted; of the rest no kind beyond what was
      // sent. How much a 4 KiB queue loses depends on how often the CAN
      // thread gets the guest's CPU (it drains the socket as fast as it can;
      // measured 12 713 of 27 000 with both host cores busy; the per-tick
      // receive on the sim thread before lost over half)
      EXPECT_GT(dropped, 0u);
      for (const auto& [k, r] : drop_reason) EXPECT_LE(reason[r].get<uint64_t>(), kind[k].get<uint64_t>()) << k;
    }
    // no crash, a clean exit, and the loop ran every tick of its simulated
    // time (timings under the guest's stalls are reported, not asserted)
    EXPECT_EQ(j["ticks"].get<int64_t>(), std::lround(kRunS / kStepS));
    EXPECT_DOUBLE_EQ(j["sim_time_s"].get<double>(), kRunS);
    EXPECT_FALSE(j["interrupted"].get<bool>());
    EXPECT_TRUE(j["error"].is_null());
    EXPECT_EQ(j["loop_jitter_us"]["count"].get<int64_t>(), std::lround(kRunS / kStepS));
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(work);
}

}  // namespace
