// Faults injected into whole `selene run`s, and what must survive them: a
// kill, a termination, a disk that fills, a renderer that cannot keep up;
// and determinism: the same scenario and seed give the same bits.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <dds/dds.h>

#include "ros2.h"
#include "selene/io/dds.h"
#include "selene/io/mcap.h"
#include "selene/io/telemetry_log.h"
#include "selene/runtime/check.h"
#include "cli_support.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

using selene_test::ReadJson;
using selene_test::Slurp;
using selene_test::TempDir;

// `selene ARGS` in the background through bash (so a test can set ulimits),
// output to log; returns the pid of selene itself (bash execs it).
pid_t Spawn(const std::string& args, const fs::path& log, const std::string& before = "") {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = before + "exec " + selene_test::SeleneBinary() + " " + args + " > " + log.string() + " 2>&1";
    execl("/bin/bash", "bash", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Waits until the telemetry log has a first sample; returns its time.
double WaitForFirstSample(const fs::path& file, pid_t pid) {
  for (int k = 0; k < 600; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fs::exists(file)) {
      try {
        const auto r = selene::io::ReadTelemetryLog(file);
        if (!r.rows.empty()) return r.rows.front()[0];
      } catch (const std::exception&) {
      }
    }
    if (waitpid(pid, nullptr, WNOHANG) == pid) return -1;
  }
  return -1;
}

const std::string kVehicle = selene_test::SourceDir() + "/vehicle/models/ler.yaml";

// A rover driving across a small field in real time, its telemetry logged.
fs::path RealTimeScenario(const fs::path& dir, const std::string& more_io = "") {
  std::ofstream(dir / "w.csv") << "x_m,y_m\n200,0\n";
  std::ofstream(dir / "s.yaml") << "time: {step_s: 0.01, duration_s: 60}\nloop: {mode: realtime}\n"
                                   "traverse: {waypoints_file: w.csv, speed_m_s: 1.0}\n"
                                   "rover: {model: multibody, vehicle_file: " + kVehicle + "}\n"
                                   "io: {telemetry_log_hz: 50" + more_io + "}\n";
  return dir / "s.yaml";
}

// SIGKILL: nothing runs at exit, yet the telemetry log and the DDS
// recording (MCAP) read back up to at most the last second before the kill.
TEST(Fault, SigkillLeavesTheRecordingsReadableUpToTheLastSecond) {
  const fs::path dir = TempDir("kill");
  const int domain = 1 + (getpid() + 31) % 200;
  const fs::path scenario =
      RealTimeScenario(dir, ", dds: {enabled: true, record: true, domain_id: " + std::to_string(domain) +
                                ", namespace: kill" + std::to_string(getpid()) + "}");
  const pid_t pid = Spawn("run " + scenario.string() + " --out " + (dir / "out").string(), dir / "log");
  const double first = WaitForFirstSample(dir / "out/telemetry.csv", pid);
  ASSERT_GE(first, 0) << Slurp(dir / "log");
  const auto seen = Clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const double alive_s = std::chrono::duration<double>(Clock::now() - seen).count();
  kill(pid, SIGKILL);
  EXPECT_EQ(Wait(pid), 128 + SIGKILL);
  const auto r = selene::io::ReadTelemetryLog(dir / "out/telemetry.csv");  // every complete line parses
  ASSERT_FALSE(r.rows.empty());
  const double last = r.rows.back()[0];
  EXPECT_GE(last - first, alive_s - 1.0);  // at most the last second lost
  for (size_t k = 1; k < r.rows.size(); ++k) ASSERT_NEAR(r.rows[k][0] - r.rows[k - 1][0], 0.02, 1e-9) << k;
  // the recording: no summary, no footer, but its chunks up to the last second
  const selene::io::McapContents m = selene::io::ReadMcap(dir / "out/dds.mcap", /*recover=*/true);
  ASSERT_FALSE(m.messages.empty());
  EXPECT_FALSE(m.closed);
  EXPECT_THROW(selene::io::ReadMcap(dir / "out/dds.mcap"), selene::Error);  // and the strict reader says so
  uint64_t lo = UINT64_MAX, hi = 0;
  for (const auto& msg : m.messages) {
    lo = std::min(lo, msg.log_time_ns);
    hi = std::max(hi, msg.log_time_ns);
  }
  const double span_s = 1e-9 * static_cast<double>(hi - lo);
  std::printf("killed %.2f s after the first sample: the log reaches t = %.2f s (first %.2f s), %zu rows%s; the "
              "recording holds %zu messages over %.2f s%s\n",
              alive_s, last, first, r.rows.size(), r.truncated ? ", last line cut short" : "", m.messages.size(),
              span_s, m.truncated ? ", cut inside a record" : "");
  EXPECT_GE(span_s, alive_s - 1.0);
  EXPECT_FALSE(fs::exists(dir / "out/report.json"));  // nothing ran at exit: the files alone survived
}

// SIGTERM and SIGINT: a clean stop — the loop ends, the telemetry log is
// complete to the last tick, the report is written and says so.
TEST(Fault, SigtermAndSigintStopCleanlyWithFilesClosed) {
  for (const int sig : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(sig == SIGTERM ? "SIGTERM" : "SIGINT");
    const fs::path dir = TempDir(sig == SIGTERM ? "term" : "int");
    const int domain = 1 + (getpid() + 37 + sig) % 200;
    const fs::path scenario =
        RealTimeScenario(dir, ", dds: {enabled: true, record: true, domain_id: " + std::to_string(domain) +
                                  ", namespace: stop" + std::to_string(getpid()) + "}");
    const pid_t pid = Spawn("run " + scenario.string() + " --out " + (dir / "out").string(), dir / "log");
    ASSERT_GE(WaitForFirstSample(dir / "out/telemetry.csv", pid), 0) << Slurp(dir / "log");
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    kill(pid, sig);
    EXPECT_EQ(Wait(pid), 130) << Slurp(dir / "log");
    const auto j = ReadJson(dir / "out/report.json");
    EXPECT_TRUE(j["interrupted"].get<bool>());
    const auto r = selene::io::ReadTelemetryLog(dir / "out/telemetry.csv");
    EXPECT_FALSE(r.truncated);
    ASSERT_FALSE(r.rows.empty());
    EXPECT_EQ(j["telemetry_log"]["samples_written"].get<size_t>(), r.rows.size());
    EXPECT_EQ(j["telemetry_log"]["samples_dropped"], 0);
    // the last sample is of the last tick's 20 ms period
    const double end = j["sim_time_s"].get<double>();
    EXPECT_LE(r.rows.back()[0], end + 1e-9);
    EXPECT_GT(r.rows.back()[0], end - 0.02 - 1e-9);
    EXPECT_NEAR(r.rows.back()[1], j["final_position_m"][0].get<double>(), 0.05);
    // the DDS recording was closed: it reads back whole, without recovery
    selene::io::McapContents m;
    ASSERT_NO_THROW(m = selene::io::ReadMcap(dir / "out/dds.mcap")) << Slurp(dir / "log");
    EXPECT_TRUE(m.closed);
    EXPECT_GT(m.messages.size(), 50u);
  }
}

// The disk fills while recording (here the file size limit, which fails the
// write with EFBIG as a full disk fails it with ENOSPC): the loop runs to
// its end, the report is written and names the error, what was recorded
// reads back, and the run's exit status says it failed.
TEST(Fault, DiskFillingDuringRecordingIsReportedAndTheRunGoesOn) {
  const fs::path dir = TempDir("full");
  std::ofstream(dir / "w.csv") << "x_m,y_m\n50,0\n";
  std::ofstream(dir / "s.yaml") << "time: {step_s: 0.01, duration_s: 60}\nloop: {mode: batch}\n"
                                   "traverse: {waypoints_file: w.csv, speed_m_s: 1.0}\n"
                                   "rover: {model: multibody, vehicle_file: " + kVehicle + "}\n"
                                   "io: {telemetry_log_hz: 100}\n";
  // 96 KiB per file (bash counts ulimit -f in 1024-byte blocks): the log
  // needs ~3 MB, the report ~10 KB
  const pid_t pid = Spawn("run " + (dir / "s.yaml").string() + " --out " + (dir / "out").string(), dir / "log",
                          "ulimit -f 96; ");
  EXPECT_EQ(Wait(pid), 1);
  const std::string log = Slurp(dir / "log");
  EXPECT_NE(log.find((dir / "out/telemetry.csv").string() + ": write failed at t = "), std::string::npos) << log;
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  EXPECT_NE(log.find("samples lost; the report has the rest"), std::string::npos) << log;
  const auto j = ReadJson(dir / "out/report.json");
  EXPECT_NEAR(j["sim_time_s"].get<double>(), 60.0, 1e-9);  // the loop went on to the end
  EXPECT_EQ(j["ticks"].get<int>(), 6000);
  const auto& tl = j["telemetry_log"];
  EXPECT_NE(tl["error"].get<std::string>().find("File too large"), std::string::npos);
  EXPECT_EQ(tl["samples_written"].get<int>() + tl["samples_lost"].get<int>(), 6000);
  const auto r = selene::io::ReadTelemetryLog(dir / "out/telemetry.csv");
  EXPECT_EQ(r.rows.size(), tl["samples_written"].get<size_t>());
  EXPECT_GT(r.rows.size(), 100u);
  EXPECT_LE(fs::file_size(dir / "out/telemetry.csv"), 96u * 1024);
}

// A renderer far slower than its camera rate (large frames on a CPU
// rasteriser): the real-time loop does not wait for it — every tick runs,
// the renderer takes the newest state when it is free, and the skipped
// camera periods are counted.
TEST(Fault, AStalledRendererDoesNotHoldTheLoop) {
  const fs::path dir = TempDir("render_stall");
  std::ofstream(dir / "s.yaml") << "time: {step_s: 0.01, duration_s: 6}\nloop: {mode: realtime}\n"
                                   "render: {enabled: true, rate_hz: 30, width: 2560, height: 1920, "
                                   "soft_shadows: true, window_m: 256}\n"
                                   "rover: {model: multibody, vehicle_file: " + kVehicle + ", command: external}\n"
                                   "io: {telemetry_log_hz: 10}\n";
  // the commands: a replayed plan (standing still)
  std::ofstream(dir / "plan.csv") << "t_s,v_m_s,w_rad_s\n0,0,0\n5,0,0\n";
  const pid_t pid = Spawn("replay " + (dir / "plan.csv").string() + " --scenario " + (dir / "s.yaml").string() +
                              " --out " + (dir / "out").string(),
                          dir / "log");
  EXPECT_EQ(Wait(pid), 0) << Slurp(dir / "log");
  const auto j = ReadJson(dir / "out/report.json");
  ASSERT_TRUE(j.contains("render")) << j.dump();
  const auto& rj = j["render"];
  std::printf("stalled renderer: %s; loop wall %.2f s for %.2f s, %d deadline misses\n", rj.dump().c_str(),
              j["wall_time_s"].get<double>(), j["sim_time_s"].get<double>(), j["deadline_misses"].get<int>());
  EXPECT_EQ(j["ticks"].get<int>(), 600);
  EXPECT_LT(rj["frames"].get<int>(), 180);  // far fewer than 6 s at 30 Hz: the renderer fell behind
  EXPECT_GT(rj["late_frames"].get<int>(), 0) << rj.dump();  // frames took longer than the camera period
  EXPECT_GE(rj["frames"].get<int>(), 1);
  // the loop kept real time: it did not wait a frame's time anywhere
  EXPECT_LT(j["wall_time_s"].get<double>(), j["sim_time_s"].get<double>() + 1.0);
  EXPECT_EQ(selene::io::ReadTelemetryLog(dir / "out/telemetry.csv").rows.size(), 60u);
}

// Determinism: the same scenario and seed give bit-identical telemetry and
// images in batch, over terrain, soil drawn from its spread by the seed,
// the multibody rover and the renderer; another seed gives another run.
TEST(Determinism, SameScenarioAndSeedGiveTheSameBits) {
  const fs::path dir = TempDir("determinism");
  const std::string synth = selene_test::SeleneBinary() +
                            " terrain synth --size 129 --spacing 0.5 --seed 5 --fbm-rms 0.2 --rock-density 0.2 "
                            "--crater-density 0.01 --site -20,30 --cache " + (dir / "cache").string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(synth.c_str()), 0);
  std::ofstream(dir / "w.csv") << "x_m,y_m\n12,6\n";
  std::ofstream(dir / "s.yaml") << "time: {epoch_utc: 2026-03-27T13:00:00Z, step_s: 0.01, duration_s: 8}\n"
                                   "loop: {mode: batch}\nsite: {lat_deg: -20, lon_deg: 30}\nterrain: {cache: cache}\n"
                                   "traverse: {waypoints_file: w.csv, speed_m_s: 1.0, start_x_m: -10}\n"
                                   "rover: {model: multibody, vehicle_file: " + kVehicle + "}\n"
                                   "soil: {perturb: true}\n"
                                   "render: {enabled: true, rate_hz: 2, width: 80, height: 60, window_m: 64, "
                                   "save_every: 1, camera: chase}\n"
                                   "io: {telemetry_log_hz: 100}\n";
  const auto run = [&](const std::string& out, int seed) {
    const pid_t pid = Spawn("run " + (dir / "s.yaml").string() + " --seed " + std::to_string(seed) + " --out " +
                                (dir / out).string(),
                            dir / (out + ".log"));
    return Wait(pid);
  };
  ASSERT_EQ(run("a", 11), 0) << Slurp(dir / "a.log");
  ASSERT_EQ(run("b", 11), 0) << Slurp(dir / "b.log");
  ASSERT_EQ(run("c", 12), 0) << Slurp(dir / "c.log");
  // the outputs' hash: telemetry and every frame, in order
  const auto digest = [&](const std::string& out) {
    std::string all = Slurp(dir / out / "telemetry.csv");
    std::vector<fs::path> frames;
    for (const auto& e : fs::directory_iterator(dir / out / "frames")) frames.push_back(e.path());
    std::sort(frames.begin(), frames.end());
    for (const auto& f : frames) all += f.filename().string() + Slurp(f);
    return std::pair{std::hash<std::string>{}(all), frames.size()};
  };
  const auto [a, na] = digest("a");
  const auto [b, nb] = digest("b");
  const auto [c, nc] = digest("c");
  std::printf("hashes: seed 11 %016zx, again %016zx; seed 12 %016zx (%zu frames, %zu telemetry rows)\n", a, b, c, na,
              selene::io::ReadTelemetryLog(dir / "a/telemetry.csv").rows.size());
  EXPECT_EQ(na, 16u);  // 8 s at 2 Hz
  EXPECT_EQ(a, b);
  EXPECT_EQ(Slurp(dir / "a/telemetry.csv"), Slurp(dir / "b/telemetry.csv"));
  EXPECT_NE(Slurp(dir / "a/telemetry.csv"), Slurp(dir / "c/telemetry.csv"));  // another seed, other soil
  EXPECT_NE(a, c);
}

// A DDS command source that floods (as fast as a peer can write) with
// garbage among the commands (NaN, infinities, speeds beyond the limits),
// then stops: every garbage command is rejected and counted, the valid
// ones drive the rover, the loop keeps real time through the flood, and the
// watchdog stops the rover when the stream ends.
TEST(Fault, DdsFloodWithGarbageThenSilence) {
  const fs::path dir = TempDir("dds_flood");
  const int domain = 1 + (getpid() + 77) % 200;
  const std::string ns = "flood" + std::to_string(getpid());
  std::ofstream(dir / "s.yaml") << "time: {step_s: 0.01, duration_s: 8}\nloop: {mode: realtime}\n"
                                   "rover: {model: multibody, command: external, vehicle_file: " + kVehicle + "}\n"
                                   "io: {telemetry_log_hz: 20, dds: {enabled: true, domain_id: " +
                                       std::to_string(domain) + ", namespace: " + ns + "}}\n";
  selene::io::DdsConfig c;  // the shipped loopback configuration
  c.domain_id = static_cast<uint32_t>(domain);
  c.ns = ns;
  selene::io::DdsParticipant peer(c);
  const dds_entity_t topic = dds_create_topic(peer.handle(), &geometry_msgs_msg_dds__Twist__desc,
                                              selene::io::RosTopic(ns, "cmd_vel").c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_entity_t writer = dds_create_writer(peer.handle(), topic, q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(writer, 0);
  const pid_t pid = Spawn("run " + (dir / "s.yaml").string() + " --out " + (dir / "out").string(), dir / "log");
  // wait for the run's reader to match
  for (int k = 0; k < 200; ++k) {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(writer, &st);
    if (st.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  // 3 s of flood: one garbage command in four
  const double garbage[] = {std::nan(""), INFINITY, 50.0, -1e300};
  int sent = 0, sent_garbage = 0;
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::seconds(3)) {
    geometry_msgs_msg_dds__Twist_ m{};
    if (sent % 4 == 3) {
      m.linear.x = garbage[(sent / 4) % 4];
      ++sent_garbage;
    } else {
      m.linear.x = 0.8;
    }
    if (dds_write(writer, &m) == DDS_RETCODE_OK) ++sent;
  }
  // then silence
  EXPECT_EQ(Wait(pid), 0) << Slurp(dir / "log");
  const auto j = ReadJson(dir / "out/report.json");
  const auto& d = j["dds"];
  std::printf("flood: %d commands written (%d garbage); received %d, rejected %d, watchdog stops %d; %d ticks in "
              "%.2f s wall, %d deadline misses; the rover drove %.2f m\n",
              sent, sent_garbage, d["commands_received"].get<int>(), d["commands_rejected"].get<int>(),
              d["watchdog_stops"].get<int>(), j["ticks"].get<int>(), j["wall_time_s"].get<double>(),
              j["deadline_misses"].get<int>(), j["distance_m"].get<double>());
  EXPECT_GT(sent, 1000);
  EXPECT_EQ(j["ticks"].get<int>(), 800);
  EXPECT_LT(j["wall_time_s"].get<double>(), j["sim_time_s"].get<double>() + 1.0);  // the loop kept real time
  EXPECT_GT(d["commands_received"].get<int>(), 100);
  EXPECT_LE(d["commands_received"].get<int>(), sent);
  EXPECT_GT(d["commands_rejected"].get<int>(), 0);
  // what is received is checked one by one: no garbage reaches the rover
  const auto r = selene::io::ReadTelemetryLog(dir / "out/telemetry.csv");
  ASSERT_FALSE(r.rows.empty());
  for (const auto& row : r.rows) ASSERT_TRUE(std::isfinite(row[7]) && std::abs(row[7]) < 1.5) << row[0];
  EXPECT_GT(j["distance_m"].get<double>(), 0.5);  // the valid commands drove it
  // and the silence stopped it (once more where a loaded machine stalled the
  // flood's delivery past the watchdog: a stop as it should be)
  EXPECT_GE(d["watchdog_stops"].get<int>(), 1);
  EXPECT_LT(std::abs(r.rows.back()[7]), 0.05);
}

}  // namespace
