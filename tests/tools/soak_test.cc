// The soak (hardening): a long real-time `selene drive` with everything a
// session runs at once: a console client that reconnects and drives, DDS
// telemetry and its MCAP recording. Watched from /proc for what grows when
// it should not (resident memory, descriptors, threads), and checked at the
// end for counters that disagree. SELENE_SOAK_S: the run's length (120 s
// by default, CI's share); SELENE_SOAK_RECONNECT_S: a client's session
// (30 s); SELENE_SOAK_STRICT=1 also bounds the deadline misses;
// SELENE_SOAK_ARGS: more arguments for `selene drive` (a deployment's
// settings, e.g. "--set loop.rt_priority=50" for a SCHED_FIFO loop).
#include <dirent.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "selene/io/mcap.h"
#include "cli_support.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using selene_test::ReadJson;
using selene_test::Slurp;
using selene_test::TempDir;

double EnvSeconds(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::stod(v) : fallback;
}

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// What /proc says of a process at one instant; rss_kb < 0: it has exited
// (a zombie has no VmRSS).
struct ProcSample {
  double t_s = 0;    // since the launch
  int session = -1;  // the console client connected then (-1: none, or just starting)
  long rss_kb = -1;
  int threads = -1, fds = -1;
};

ProcSample ReadProc(pid_t pid) {
  ProcSample s;
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    std::istringstream l(line);
    std::string key;
    l >> key;
    if (key == "VmRSS:") l >> s.rss_kb;
    if (key == "Threads:") l >> s.threads;
  }
  if (DIR* d = opendir(("/proc/" + std::to_string(pid) + "/fd").c_str())) {
    s.fds = 0;
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') ++s.fds;
    closedir(d);
  }
  return s;
}

// One console client: hold.mjs, connected for its seconds, driving at 10 Hz.
struct Session {
  double start_s = 0, end_s = 0;
  int64_t twists_published = -1;
  nlohmann::json received;  // messages by topic
  std::string output;
};

// hold.mjs prints what it received, not what it published; this preload
// counts its publishes where they leave it: each /cmd_vel Twist is one
// binary clientMessageData frame (opcode 1) handed to an open WebSocket
// (ws, the module hold.mjs imports; ESM and require share its class).
std::string TwistCounter(const std::string& hold_dir) {
  return "const WebSocket = require(require.resolve('ws', { paths: [" + nlohmann::json(hold_dir).dump() + "] }));\n"
         "let twists = 0;\n"
         "const send = WebSocket.prototype.send;\n"
         "WebSocket.prototype.send = function (data, ...rest) {\n"
         "  if (typeof data !== 'string' && data[0] === 1 && this.readyState === WebSocket.OPEN) ++twists;\n"
         "  return send.call(this, data, ...rest);\n"
         "};\n"
         "process.on('exit', () => process.stderr.write(JSON.stringify({ twists_published: twists }) + '\\n'));\n";
}

nlohmann::json LastJsonLine(const std::string& text) {
  std::istringstream in(text);
  nlohmann::json j;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') j = nlohmann::json::parse(line, nullptr, false);
  return j;
}

// The sanitizer builds skip it: their allocators' quarantine and shadow
// memory make resident memory grow and shrink for reasons of their own, so
// its figures say nothing of Selene's; the Release suite runs it.
TEST(Soak, DriveWithConsoleDdsAndRecordingStaysFlat) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the soak measures memory: Release only";
#endif
  const double duration_s = EnvSeconds("SELENE_SOAK_S", 120);
  const double reconnect_s = EnvSeconds("SELENE_SOAK_RECONNECT_S", 30);
  const char* strict_env = std::getenv("SELENE_SOAK_STRICT");
  const bool strict = strict_env && std::string(strict_env) == "1";
  constexpr double kSampleS = 5;
  // a session needs samples of its own to show its level, after its start-up
  constexpr double kSettleS = 3;
  ASSERT_GE(reconnect_s, 2 * kSampleS + kSettleS) << "SELENE_SOAK_RECONNECT_S: sessions too short to sample";
  ASSERT_GE(duration_s, 3 * reconnect_s) << "SELENE_SOAK_S: fewer than three sessions, no reconnect to judge";

  const fs::path dir = TempDir("soak");
  fs::create_directories(dir);
  const fs::path log = dir / "drive.log", out = dir / "out";
  const std::string hold_dir = selene_test::SourceDir() + "/tests/hmi/foxglove_check";
  std::ofstream(dir / "count_twists.cjs") << TwistCounter(hold_dir);
  // each topic at a rate the test knows, to count the recording against
  const std::map<std::string, double> rates_hz = {
      {"odom", 20}, {"imu", 50}, {"joint_states", 20}, {"battery_state", 1}, {"selene/link_status", 5}};
  const std::map<std::string, std::string> rate_keys = {{"odom", "odom_rate_hz"},
                                                        {"imu", "imu_rate_hz"},
                                                        {"joint_states", "joint_states_rate_hz"},
                                                        {"battery_state", "battery_rate_hz"},
                                                        {"selene/link_status", "link_status_rate_hz"}};
  const std::string ns = "soak" + std::to_string(getpid());
  // the participant stays on loopback: Selene's shipped Cyclone
  // configuration, as io.dds.config_file is left empty. Small frames keep
  // the two render threads (llvmpipe on CI) from taking the cores the loop
  // needs; the console still gets both views at the camera rate.
  std::string args = "drive --port 0 --duration " + std::to_string(duration_s) + " --out " +
                     out.string() + " --set io.dds.enabled=true --set io.dds.record=true --set io.dds.domain_id=" +
                     std::to_string(1 + getpid() % 200) + " --set io.dds.namespace=" + ns +
                     " --set render.width=320 --set render.height=240 --set render.window_m=256";
  for (const auto& [topic, hz] : rates_hz) args += " --set io.dds." + rate_keys.at(topic) + "=" + std::to_string(hz);
  if (const char* extra = std::getenv("SELENE_SOAK_ARGS"); extra && *extra) args += std::string(" ") + extra;

  const Clock::time_point t0 = Clock::now();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = "exec " + selene_test::SeleneBinary() + " " + args + " > " + log.string() + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // whatever fails below, selene does not outlive the test; its exit status otherwise
  struct Child {
    pid_t pid;
    int status = -1;
    bool Exited() {
      if (pid <= 0) return true;
      int s = 0;
      if (waitpid(pid, &s, WNOHANG) != pid) return false;
      status = WIFEXITED(s) ? WEXITSTATUS(s) : 128 + WTERMSIG(s);
      pid = 0;
      return true;
    }
    ~Child() {
      if (pid <= 0) return;
      kill(pid, SIGINT);
      for (int k = 0; k < 200 && !Exited(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (pid > 0) {
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
      }
    }
  } child{pid};
  const auto diagnosis = [&] { return "\nselene drive's log:\n" + Slurp(log); };

  std::string url;
  for (int k = 0; k < 600 && url.empty() && !child.Exited(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(log);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("console: http://", 0) == 0) url = "ws://" + line.substr(16, line.size() - 17);
  }
  ASSERT_FALSE(url.empty()) << "no console URL printed" << diagnosis();

  // /proc every few seconds, each sample marked with the client connected
  // then (from kSettleS after its start: node up, connected, subscribed)
  std::mutex samples_mutex;
  std::vector<ProcSample> samples;
  std::atomic<int> session_now{-1};
  std::atomic<double> session_from{1e300};
  std::atomic<bool> stop_sampling{false};
  std::thread sampler([&] {
    for (auto next = Clock::now(); !stop_sampling.load(); next += std::chrono::milliseconds(static_cast<int>(kSampleS * 1000))) {
      while (Clock::now() < next && !stop_sampling.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (stop_sampling.load()) break;
      ProcSample s = ReadProc(pid);
      if (s.rss_kb < 0) continue;
      s.t_s = Since(t0);
      const int k = session_now.load();
      s.session = k >= 0 && s.t_s >= session_from.load() ? k : -1;
      // printed as taken, so that a long run that fails keeps its figures
      std::printf("soak sample t %.0f s client %d: rss %ld kB, threads %d, descriptors %d\n", s.t_s, s.session,
                  s.rss_kb, s.threads, s.fds);
      std::fflush(stdout);
      std::lock_guard<std::mutex> lock(samples_mutex);
      samples.push_back(s);
    }
  });
  struct Joiner {
    std::atomic<bool>* stop;
    std::thread* t;
    ~Joiner() {
      stop->store(true);
      if (t->joinable()) t->join();
    }
  } joiner{&stop_sampling, &sampler};

  // clients back to back, so commands flow all the time, the last one done
  // a few seconds before the run ends (its Twists all counted, none cut off)
  std::vector<Session> sessions;
  const double clients_until = duration_s - 5;
  while (clients_until - Since(t0) >= 2 * kSampleS + kSettleS) {
    Session s;
    s.start_s = Since(t0);
    const double secs = std::min(reconnect_s, clients_until - s.start_s);
    const fs::path err = dir / ("hold_" + std::to_string(sessions.size()) + ".err");
    session_from.store(s.start_s + kSettleS);
    session_now.store(static_cast<int>(sessions.size()));
    s.output = selene_test::Run("cd " + hold_dir + " && timeout -k 5 " + std::to_string(static_cast<int>(secs) + 30) +
                                " node --require " + (dir / "count_twists.cjs").string() + " hold.mjs " + url + " " +
                                std::to_string(secs) + " 2> " + err.string()).output;
    session_now.store(-1);
    s.end_s = Since(t0);
    const nlohmann::json got = LastJsonLine(s.output);
    const nlohmann::json pub = LastJsonLine(Slurp(err));
    ASSERT_TRUE(got.is_object() && got.contains("counts")) << "session " << sessions.size() << ": " << s.output
                                                            << Slurp(err) << diagnosis();
    ASSERT_TRUE(pub.is_object() && pub.contains("twists_published")) << Slurp(err);
    s.received = got["counts"];
    s.twists_published = pub["twists_published"].get<int64_t>();
    sessions.push_back(s);
    ASSERT_FALSE(child.Exited()) << "selene drive ended during session " << sessions.size() - 1 << diagnosis();
  }
  // the run ends at its duration (simulated time) by itself; a loop that
  // misses cycles on a loaded machine falls behind the wall clock (an hour
  // on this 2-core machine beside three builds ended 3.5 % late), so the
  // wait allows a quarter of the duration on top
  const double wait_s = 1.25 * duration_s + 120;
  while (!child.Exited() && Since(t0) < wait_s) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(child.Exited()) << "selene drive still running " << Since(t0) - duration_s
                              << " s past its duration (simulated time lags the wall clock by the missed cycles)"
                              << diagnosis();
  stop_sampling.store(true);
  sampler.join();
  ASSERT_EQ(child.status, 0) << diagnosis();
  const auto j = ReadJson(out / "report.json");
  ASSERT_TRUE(j["error"].is_null()) << j["error"];
  EXPECT_FALSE(j["interrupted"].get<bool>());
  const nlohmann::json& console = j["drive"]["console"];
  const nlohmann::json& link = j["drive"]["link"];
  const nlohmann::json& dds = j["dds"];

  // -- resources: flat once warm, and each reconnect back to the first
  // client's level
  ASSERT_GE(samples.size(), 6u);
  const double warm_s = std::min(60.0, duration_s / 3);
  const auto warm = std::find_if(samples.begin(), samples.end(), [&](const ProcSample& s) { return s.t_s >= warm_s; });
  ASSERT_NE(warm, samples.end());
  // the end: the last samples while a client still drove
  std::vector<ProcSample> loaded;
  for (const ProcSample& s : samples)
    if (s.t_s <= sessions.back().end_s) loaded.push_back(s);
  ASSERT_GE(loaded.size(), 3u);
  long rss_end = 0, rss_max = 0;
  for (size_t k = loaded.size() - 3; k < loaded.size(); ++k) rss_end = std::max(rss_end, loaded[k].rss_kb);
  for (const ProcSample& s : samples) rss_max = std::max(rss_max, s.rss_kb);
  const double rss_growth = static_cast<double>(rss_end) / static_cast<double>(warm->rss_kb) - 1;
  const auto series = [&] {
    std::ostringstream m;
    m << "\nsamples (s: MiB, fds, threads, session):";
    for (const ProcSample& s : samples)
      m << " " << static_cast<int>(s.t_s) << ": " << s.rss_kb / 1024 << ", " << s.fds << ", " << s.threads << ", "
        << s.session << ";";
    return m.str();
  };
  EXPECT_LE(rss_growth, 0.05) << "resident memory " << warm->rss_kb << " kB at " << warm->t_s << " s, " << rss_end
                              << " kB at the end" << series();
  // per session: the most descriptors and threads seen while it was connected
  std::vector<int> fds(sessions.size(), -1), threads(sessions.size(), -1);
  for (const ProcSample& s : samples) {
    if (s.session < 0) continue;
    fds[s.session] = std::max(fds[s.session], s.fds);
    threads[s.session] = std::max(threads[s.session], s.threads);
  }
  for (size_t k = 0; k < sessions.size(); ++k) {
    ASSERT_GE(fds[k], 0) << "no sample while session " << k << " was connected";
    EXPECT_LE(fds[k], fds[0] + 2) << "descriptors in session " << k << " (the first: " << fds[0] << ")" << series();
    EXPECT_LE(threads[k], threads[0] + 2) << "threads in session " << k << " (the first: " << threads[0] << ")"
                                          << series();
  }

  // -- every client connected, was fed and drove
  EXPECT_EQ(console["connections"].get<size_t>(), sessions.size());
  double connected_s = 0;
  int64_t published = 0, delayed_received = 0;
  for (size_t k = 0; k < sessions.size(); ++k) {
    const Session& s = sessions[k];
    for (const char* topic : {"/odom", "/camera/delayed", "/camera/predicted", "/link"})
      EXPECT_GT(s.received.value(topic, 0), 0) << "session " << k << " received no " << topic << ": " << s.output;
    EXPECT_GT(s.twists_published, 0) << "session " << k;
    published += s.twists_published;
    delayed_received += s.received.value("/camera/delayed", 0);
    connected_s += s.end_s - s.start_s;
  }
  // every Twist a client published reached the console: taken or rejected
  // (the clients end their sessions themselves, after their last send)
  EXPECT_EQ(console["twists"].get<int64_t>() + console["twists_rejected"].get<int64_t>(), published);
  EXPECT_EQ(console["twists_rejected"].get<int64_t>(), 0);  // hold.mjs sends only valid ones
  EXPECT_EQ(console["bad_messages"].get<int64_t>(), 0);
  EXPECT_EQ(console["dropped_for_slow_clients"].get<int64_t>(), 0);
  EXPECT_EQ(console["slow_clients_disconnected"].get<int64_t>(), 0);
  // the console is the rover's command source (hold.mjs drives at 0.5 m/s):
  // at a fifth of that it moved, not merely counted -- over the first
  // minute: on the default scenario's rocky ground the circle it drives
  // ends against a rock or a crater wall sooner or later (a 5-minute run
  // drove 24.6 m and then stood), which says nothing of the session
  EXPECT_GT(j["distance_m"].get<double>(), 0.1 * std::min(connected_s, 60.0));

  // -- images: each rendered frame goes onto the image link; a client sees
  // at most those not dropped on it, and about all of them while connected
  const int64_t rendered = link["images_rendered"].get<int64_t>();
  const int64_t images_dropped = link["images_dropped"].get<int64_t>();
  EXPECT_EQ(rendered, j["drive"]["real_view_frames"].get<int64_t>());
  EXPECT_LE(images_dropped + link["images_degraded"].get<int64_t>(), rendered);
  EXPECT_LE(delayed_received, rendered - images_dropped);
  // (less the first downlink delay and each client's start-up)
  EXPECT_GE(static_cast<double>(delayed_received), 0.8 * static_cast<double>(rendered - images_dropped) * connected_s / duration_s);

  // -- DDS telemetry: every tick with a topic due pushes one sample, queued
  // or dropped; the recording holds each topic's messages of those
  const int64_t ticks = j["ticks"].get<int64_t>();
  const double step_s = j["step_s"].get<double>();
  EXPECT_EQ(ticks, std::llround(duration_s / step_s));
  const bool battery = j.contains("battery_soc_final");  // battery_state only with the power assembly
  std::map<std::string, int64_t> every, expected;
  for (const auto& [topic, hz] : rates_hz) every[topic] = std::max<int64_t>(1, std::llround(1.0 / (hz * step_s)));
  int64_t pushes = 0;
  for (int64_t t = 0; t < ticks; ++t) {
    bool due = false;
    for (const auto& [topic, e] : every) {
      if (t % e != 0) continue;
      due = true;  // (the battery's rate makes a sample due even without the power assembly)
      if (topic != "battery_state" || battery) ++expected[topic];
    }
    pushes += due;
  }
  const int64_t telemetry_dropped = dds["telemetry_dropped"].get<int64_t>();
  EXPECT_EQ(dds["telemetry_queued"].get<int64_t>() + telemetry_dropped, pushes);
  // the recording: closed (ReadMcap refuses an unclosed file), as many
  // messages as the recorder counted, each topic's from its rate
  selene::io::McapContents rec;
  ASSERT_NO_THROW(rec = selene::io::ReadMcap(out / "dds.mcap")) << diagnosis();
  EXPECT_TRUE(rec.closed);
  EXPECT_EQ(rec.messages.size(), j["recording"]["messages"].get<size_t>());
  std::map<std::string, int64_t> recorded;
  for (const auto& m : rec.messages) ++recorded[rec.channels.at(m.channel_id).topic];
  std::string counts;
  for (const auto& [topic, e] : every) {
    const int64_t n = recorded["/" + ns + "/" + topic];
    counts += " " + topic + " " + std::to_string(n) + "/" + std::to_string(expected[topic]);
    // a dropped sample takes one message of each topic due with it
    EXPECT_LE(n, expected[topic]) << topic;
    EXPECT_GE(n, expected[topic] - telemetry_dropped) << topic;
  }
  const int64_t cmd_vel = recorded["/" + ns + "/cmd_vel"];

  // -- the loop: a shared CI machine misses deadlines for reasons not of
  // Selene's making (tests never assert timings); a dedicated one is held
  // to 1 in 10 000 ticks with SELENE_SOAK_STRICT=1
  const int64_t misses = j["deadline_misses"].get<int64_t>();
  const double misses_per_10k = 1e4 * static_cast<double>(misses) / static_cast<double>(ticks);
  if (strict) {
    EXPECT_LE(misses_per_10k, 1.0) << misses << " deadline misses in " << ticks << " ticks";
  }

  int fds_max = 0, threads_max = 0;
  for (const ProcSample& s : samples) {
    fds_max = std::max(fds_max, s.fds);
    threads_max = std::max(threads_max, s.threads);
  }
  std::printf(
      "soak %.0f s, %zu sessions of %.0f s: RSS first %.1f warm %.1f end %.1f max %.1f MiB (%+.2f %%); fds first "
      "%d connected %d..%d max %d; threads first %d connected %d..%d max %d; deadline misses %lld (%.2f per 10k "
      "ticks, %lld ticks); twists published %lld received %lld rejected %lld; distance %.1f m; telemetry queued "
      "%lld dropped %lld; recording %zu messages:%s cmd_vel %lld; images rendered %lld dropped %lld degraded %lld "
      "received %lld; console messages %lld\n",
      duration_s, sessions.size(), reconnect_s, samples.front().rss_kb / 1024.0, warm->rss_kb / 1024.0,
      rss_end / 1024.0, rss_max / 1024.0, 100 * rss_growth, samples.front().fds,
      *std::min_element(fds.begin(), fds.end()), *std::max_element(fds.begin(), fds.end()), fds_max,
      samples.front().threads, *std::min_element(threads.begin(), threads.end()),
      *std::max_element(threads.begin(), threads.end()), threads_max, static_cast<long long>(misses), misses_per_10k,
      static_cast<long long>(ticks), static_cast<long long>(published), console["twists"].get<long long>(),
      console["twists_rejected"].get<long long>(), j["distance_m"].get<double>(),
      dds["telemetry_queued"].get<long long>(), static_cast<long long>(telemetry_dropped), rec.messages.size(),
      counts.c_str(), static_cast<long long>(cmd_vel), static_cast<long long>(rendered),
      static_cast<long long>(images_dropped), link["images_degraded"].get<long long>(),
      static_cast<long long>(delayed_received), console["messages_sent"].get<long long>());
}

}  // namespace
