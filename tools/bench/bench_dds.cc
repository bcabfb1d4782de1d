#include "bench/bench_dds.h"

#include <dds/dds.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "report/loop_summary.h"
#include "ros2.h"
#include "selene/io/dds.h"
#include "selene/runtime/check.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/loop_clock.h"

extern char** environ;

namespace selene::bench {
namespace {

// CLOCK_MONOTONIC, as steady_clock, the loop clock and the command source's
// arrival stamps read it: one scale in both processes.
int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int64_t StampNs(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<int64_t>(t.sec) * 1'000'000'000 + t.nanosec;
}

// ---- the peer ---------------------------------------------------------------

// Every publish and arrival the peer saw; Cyclone's listener threads add.
struct PeerLog {
  std::mutex mutex;
  std::vector<std::pair<int64_t, int64_t>> published;        // seq, t
  std::vector<std::array<int64_t, 2>> clock, tf;             // stamp, t
  std::vector<std::pair<double, std::array<int64_t, 2>>> odom;  // linear.x, {stamp, t}
};

template <typename Fn>
void TakeAll(dds_entity_t rd, Fn fn) {
  void* samples[16] = {nullptr};
  dds_sample_info_t infos[16];
  for (;;) {
    const dds_return_t n = dds_take(rd, samples, infos, 16, 16);
    if (n <= 0) break;
    for (int k = 0; k < n; ++k)
      if (infos[k].valid_data) fn(samples[k]);
    dds_return_loan(rd, samples, n);
  }
}

void OnOdom(dds_entity_t rd, void* arg) {
  const int64_t t = SteadyNs();  // when the application hears of it
  auto* log = static_cast<PeerLog*>(arg);
  TakeAll(rd, [&](const void* s) {
    const auto* o = static_cast<const nav_msgs_msg_dds__Odometry_*>(s);
    std::lock_guard<std::mutex> lock(log->mutex);
    log->odom.push_back({o->twist.twist.linear.x, {StampNs(o->header.stamp), t}});
  });
}
void OnClock(dds_entity_t rd, void* arg) {
  const int64_t t = SteadyNs();
  auto* log = static_cast<PeerLog*>(arg);
  TakeAll(rd, [&](const void* s) {
    const auto* c = static_cast<const rosgraph_msgs_msg_dds__Clock_*>(s);
    std::lock_guard<std::mutex> lock(log->mutex);
    log->clock.push_back({StampNs(c->clock), t});
  });
}
void OnTf(dds_entity_t rd, void* arg) {
  const int64_t t = SteadyNs();
  auto* log = static_cast<PeerLog*>(arg);
  TakeAll(rd, [&](const void* s) {
    const auto* m = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(s);
    if (m->transforms._length == 0) return;
    std::lock_guard<std::mutex> lock(log->mutex);
    log->tf.push_back({StampNs(m->transforms._buffer[0].header.stamp), t});
  });
}

dds_entity_t Topic(dds_entity_t p, const dds_topic_descriptor_t* d, const std::string& name) {
  const dds_entity_t t = dds_create_topic(p, d, name.c_str(), nullptr, nullptr);
  SELENE_THROW_UNLESS(t > 0, "bench dds peer: DDS topic '{}': {}", name, dds_strretcode(t));
  return t;
}

// A reader as ROS 2 subscribers make them: reliable, or best effort (rclcpp's
// ClockQoS) for /clock.
dds_entity_t Reader(dds_entity_t p, dds_entity_t topic, bool reliable, int depth, dds_on_data_available_fn fn,
                    PeerLog* log) {
  dds_qos_t* q = dds_create_qos();
  if (reliable)
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  else
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_listener_t* l = dds_create_listener(log);
  dds_lset_data_available(l, fn);
  const dds_entity_t r = dds_create_reader(p, topic, q, l);
  dds_delete_listener(l);  // the reader keeps a copy
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(r > 0, "bench dds peer: DDS reader: {}", dds_strretcode(r));
  return r;
}

std::string ReadLine() {
  std::string line;
  if (!std::getline(std::cin, line)) return "";
  return line;
}

// ---- the loop's side ----------------------------------------------------------

struct Tick {
  int64_t wake = 0, latch = 0, push = 0;
  int64_t arrival = -1;  // of the command latched (-1: none yet)
  int64_t seq = -1;      // the benchmark's command latched (-1: none, or a stop)
};

// A latency sample set, in us.
struct Dist {
  std::vector<double> us;
  void Add(int64_t ns) { us.push_back(static_cast<double>(ns) * 1e-3); }
  // nearest rank
  double Pct(double p) const {
    if (us.empty()) return 0;
    const size_t r = static_cast<size_t>(std::ceil(p * static_cast<double>(us.size())));
    return us[std::clamp<size_t>(r, 1, us.size()) - 1];
  }
  nlohmann::json Json() {
    std::sort(us.begin(), us.end());
    return {{"count", us.size()}, {"min", us.empty() ? 0 : us.front()}, {"p50", Pct(0.5)}, {"p99", Pct(0.99)},
            {"max", us.empty() ? 0 : us.back()}};
  }
};

// The peer process: its stdin and stdout are pipes of ours.
class PeerProcess {
 public:
  explicit PeerProcess(const std::vector<std::string>& argv) {
    int in[2], out[2];
    SELENE_THROW_UNLESS(pipe2(in, O_CLOEXEC) == 0 && pipe2(out, O_CLOEXEC) == 0, "bench dds: pipe: {}",
                        std::strerror(errno));
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid_, argv[0].c_str(), &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    close(in[0]);
    close(out[1]);
    to_ = in[1];
    from_ = fdopen(out[0], "r");
    if (rc != 0) {
      pid_ = -1;
      throw Error(fmt::format("bench dds: cannot start the peer '{}': {}", argv[0], std::strerror(rc)));
    }
  }
  ~PeerProcess() {
    if (to_ >= 0) close(to_);  // the peer reads the end of its input and stops
    if (from_) std::fclose(from_);
    if (pid_ > 0) Wait();
  }
  void Send(const std::string& line) {
    const std::string s = line + "\n";
    SELENE_THROW_UNLESS(write(to_, s.data(), s.size()) == static_cast<ssize_t>(s.size()),
                        "bench dds: the peer stopped listening ({})", std::strerror(errno));
  }
  // One line of the peer's output without its newline; false at its end.
  bool Line(std::string* line) {
    char* buf = nullptr;
    size_t cap = 0;
    const ssize_t n = getline(&buf, &cap, from_);
    if (n >= 0) line->assign(buf, static_cast<size_t>(n) - (n > 0 && buf[n - 1] == '\n'));
    std::free(buf);
    return n >= 0;
  }
  void Expect(const std::string& word, const char* when) {
    std::string line;
    SELENE_THROW_UNLESS(Line(&line) && line == word, "bench dds: the peer did not say '{}' {} (exit: {})", word,
                        when, Wait());
  }
  // The peer's exit status (waits for it).
  int Wait() {
    if (pid_ <= 0) return status_;
    int st = 0;
    while (waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  int to_ = -1;
  FILE* from_ = nullptr;
};

nlohmann::json RunRate(double rate_hz, const BenchDdsOptions& o, uint32_t domain, int index) {
  const int64_t period_ns = std::llround(1e9 / rate_hz);
  const double dt = static_cast<double>(period_ns) * 1e-9;
  io::DdsConfig config;
  config.domain_id = domain;
  config.ns = fmt::format("bench{}_{}", getpid(), index);
  io::DdsParticipant participant(config);
  io::CommandLimits limits;
  limits.max_linear_m_s = 3.0;
  // the watchdog stops only after a silence far longer than the peer's
  // longest interval (1.5 / publish_hz)
  io::DdsCommandSource source(participant, io::RosTopic(config.ns, "cmd_vel"), limits,
                              std::min(60.0, 0.5 + 3 / o.publish_hz));
  io::DdsTelemetrySink sink(participant, 256);

  std::vector<std::string> argv = o.peer_command;
  for (const std::string& a : {std::string("--domain"), std::to_string(domain), std::string("--ns"), config.ns,
                               std::string("--publish-hz"), fmt::format("{}", o.publish_hz), std::string("--seconds"),
                               fmt::format("{}", o.seconds), std::string("--seed"), std::to_string(index + 1)})
    argv.push_back(a);
  PeerProcess peer(argv);
  peer.Expect("ready", "after matching Selene's reader and writers");

  // the loop: latch -> advance -> publish, as `selene run` ticks
  MonotonicClock clock(std::llround(o.spin_us * 1e3));
  FixedRateLoop loop({.period_ns = period_ns, .mode = LoopMode::kRealTime}, &clock);
  const auto max_ticks = static_cast<int64_t>(std::ceil((o.seconds + 15) * rate_hz));
  std::vector<Tick> ticks(static_cast<size_t>(max_ticks));
  std::atomic<bool> stop{false};
  std::atomic<int64_t> ran{0};
  double x = 0, y = 0, yaw = 0;
  std::thread thread([&] {
    loop.Run(0, max_ticks,
             [&](int64_t k) {
               Tick& t = ticks[static_cast<size_t>(k)];
               t.wake = clock.NowNs();
               const int64_t now = SteadyNs();
               const io::LatchedCommand c = source.Latch(static_cast<double>(now) * 1e-9);
               // after the box was read: a command that arrived between
               // `now` and the read has a (small) negative age, and still
               // arrived before this
               t.latch = SteadyNs();
               if (c.fresh) t.arrival = now - std::llround(c.age_s * 1e9);
               t.seq = c.fresh ? DdsBenchSeq(c.v) : -1;
               // a kinematic chassis: the latched command is its velocity this tick
               const double v = c.fresh ? c.v : 0, w = c.fresh ? c.w : 0;
               yaw += w * dt;
               const double vx = v * std::cos(yaw), vy = v * std::sin(yaw);
               x += vx * dt;
               y += vy * dt;
               io::TelemetrySample s;
               s.topics = 1u << io::kOdom;  // odometry and /tf
               s.stamp_s = static_cast<double>(k + 1) * dt;
               s.x = x;
               s.y = y;
               s.yaw = yaw;
               s.vx = vx;
               s.vy = vy;
               s.wz = w;
               s.command_fresh = c.fresh;
               s.command_age_s = c.age_s;
               t.push = SteadyNs();
               sink.SetClock(s.stamp_s);
               sink.Push(s);  // a full queue drops and counts
               ran.store(k + 1, std::memory_order_release);
             },
             &stop);
  });
  struct Join {
    std::atomic<bool>* stop;
    std::thread* t;
    ~Join() {
      stop->store(true);
      if (t->joinable()) t->join();
    }
  } join{&stop, &thread};
  while (ran.load(std::memory_order_acquire) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  peer.Send("go");
  peer.Expect("done", "after publishing");
  // the last commands latched and their odometry out, then the telemetry in flight
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop.store(true);
  thread.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  peer.Send("end");

  std::vector<std::pair<int64_t, int64_t>> published;
  std::vector<std::array<int64_t, 3>> odom;  // seq, stamp, t
  std::vector<std::array<int64_t, 2>> clock_in, tf_in;
  for (std::string line; peer.Line(&line);) {
    char kind = 0;
    long long a = 0, b = 0;
    double vx = 0;
    if (std::sscanf(line.c_str(), "P %lld %lld", &a, &b) == 2) {
      published.push_back({a, b});
    } else if (std::sscanf(line.c_str(), "O %lf %lld %lld", &vx, &a, &b) == 3) {
      odom.push_back({DdsBenchSeq(vx), a, b});
    } else if (std::sscanf(line.c_str(), "%c %lld %lld", &kind, &a, &b) == 3 && (kind == 'C' || kind == 'T')) {
      (kind == 'C' ? clock_in : tf_in).push_back({a, b});
    } else {
      throw Error(fmt::format("bench dds: the peer wrote '{}' (expected P, O, C or T records)", line));
    }
  }
  const int code = peer.Wait();
  SELENE_THROW_UNLESS(code == 0, "bench dds: the peer exited with {}", code);

  const LoopStats& ls = loop.stats();
  const int64_t n_ticks = ls.ticks;
  const auto deadline = [&](const Tick& t) { return ls.start_ns + (t.wake - ls.start_ns) / period_ns * period_ns; };
  const auto tick_of = [&](int64_t stamp_ns) {
    const int64_t k = (stamp_ns + period_ns / 2) / period_ns - 1;
    return k >= 0 && k < n_ticks ? k : -1;
  };
  int64_t n_seq = 0;
  for (const auto& p : published) n_seq = std::max(n_seq, p.first + 1);
  std::vector<int64_t> first_latch(static_cast<size_t>(n_seq), -1);
  for (int64_t k = 0; k < n_ticks; ++k) {
    const int64_t s = ticks[static_cast<size_t>(k)].seq;
    if (s >= 0 && s < n_seq && first_latch[static_cast<size_t>(s)] < 0) first_latch[static_cast<size_t>(s)] = k;
  }
  // the first odometry at the peer that carries each command
  std::vector<std::array<int64_t, 2>> first_odom(static_cast<size_t>(n_seq), {-1, -1});  // tick, t
  Dist odom_delivery, clock_delivery, tf_delivery;
  int64_t foreign = 0;
  for (const auto& r : odom) {
    const int64_t k = tick_of(r[1]);
    if (k < 0) {
      ++foreign;
      continue;
    }
    odom_delivery.Add(r[2] - ticks[static_cast<size_t>(k)].push);
    if (r[0] >= 0 && r[0] < n_seq) {
      auto& f = first_odom[static_cast<size_t>(r[0])];
      if (f[0] < 0 || r[2] < f[1]) f = {k, r[2]};
    }
  }
  for (auto* in : {&clock_in, &tf_in})
    for (const auto& r : *in) {
      const int64_t k = tick_of(r[0]);
      if (k < 0) {
        ++foreign;
        continue;
      }
      (in == &clock_in ? clock_delivery : tf_delivery).Add(r[1] - ticks[static_cast<size_t>(k)].push);
    }
  Dist to_arrival, to_latch, after_deadline, to_odom;
  int64_t latched = 0, superseded = 0, odom_before_latch = 0, newest_latched = -1;
  for (int64_t s = 0; s < n_seq; ++s)
    if (first_latch[static_cast<size_t>(s)] >= 0) newest_latched = s;
  for (const auto& [s, t_pub] : published) {
    const int64_t k = first_latch[static_cast<size_t>(s)];
    if (k < 0) {
      superseded += s < newest_latched;  // a newer command came before the next latch
      continue;
    }
    ++latched;
    const Tick& t = ticks[static_cast<size_t>(k)];
    to_arrival.Add(t.arrival - t_pub);
    to_latch.Add(t.latch - t_pub);
    after_deadline.Add(t.latch - deadline(t));
    const auto& f = first_odom[static_cast<size_t>(s)];
    if (f[0] >= 0) {
      to_odom.Add(f[1] - t_pub);
      odom_before_latch += f[0] < k || f[1] < t.latch;
    }
  }
  const double goal_us = static_cast<double>(period_ns) * 1e-3 + 200;
  nlohmann::json latch_json = to_latch.Json();
  const io::TelemetryStats ts = sink.stats();
  const io::CommandSourceStats cs = source.stats();
  return {
      {"rate_hz", rate_hz},
      {"period_us", static_cast<double>(period_ns) * 1e-3},
      {"ticks", n_ticks},
      {"deadline_misses", ls.missed_cycles},
      {"overruns", ls.overruns},
      {"wake_jitter_us", report::HistogramJsonUs(ls.lateness_ns)},
      {"commands_published", published.size()},
      {"commands_received", cs.received},
      {"commands_latched", latched},
      {"commands_superseded", superseded},
      {"commands_lost", static_cast<int64_t>(published.size()) - latched - superseded},
      {"publish_to_arrival_us", to_arrival.Json()},
      {"publish_to_latch_us", latch_json},
      {"latch_after_deadline_us", after_deadline.Json()},
      {"publish_to_odometry_us", to_odom.Json()},
      {"odometry_before_latch", odom_before_latch},
      {"odometry_delivery_us", odom_delivery.Json()},
      {"clock_delivery_us", clock_delivery.Json()},
      {"tf_delivery_us", tf_delivery.Json()},
      {"samples_not_of_this_run", foreign},
      {"telemetry_dropped", ts.dropped},
      {"clock_published", ts.clock_published},
      {"goal_latch_p99_us", goal_us},
      {"goal_met", latched > 0 && latch_json["p99"].get<double>() <= goal_us},
  };
}

}  // namespace

double DdsBenchValue(int64_t seq) { return static_cast<double>(seq + 1) * 1e-6; }

int64_t DdsBenchSeq(double linear_x) {
  const double u = linear_x * 1e6;
  if (!std::isfinite(u) || u < 0.5 || u > 1e7) return -1;
  const int64_t r = std::llround(u);
  return std::abs(u - static_cast<double>(r)) < 1e-3 ? r - 1 : -1;
}

nlohmann::json BenchDds(const BenchDdsOptions& o) {
  SELENE_THROW_UNLESS(!o.rates_hz.empty() && o.rates_hz.size() <= 8, "--rates: expected 1 to 8 rates");
  for (const double r : o.rates_hz)
    SELENE_THROW_UNLESS(std::isfinite(r) && r >= 1 && r <= 10000, "--rates {}: expected 1 <= rate <= 10000 Hz", r);
  SELENE_THROW_UNLESS(std::isfinite(o.seconds) && o.seconds > 0 && o.seconds <= 3600,
                      "--seconds {}: expected 0 < seconds <= 3600", o.seconds);
  SELENE_THROW_UNLESS(std::isfinite(o.publish_hz) && o.publish_hz >= 1 && o.publish_hz <= 1000,
                      "--publish-hz {}: expected 1 <= rate <= 1000 Hz", o.publish_hz);
  // each command's linear.x is (seq + 1) us/s: within the 3 m/s limit
  SELENE_THROW_UNLESS(o.publish_hz * o.seconds * 1.5 < 2.9e6,
                      "--publish-hz {} for --seconds {}: at most 2.9 million commands", o.publish_hz, o.seconds);
  SELENE_THROW_UNLESS(!o.peer_command.empty(), "bench dds: no command to start the peer with");
  const uint32_t domain =
      o.domain_id >= 0 ? static_cast<uint32_t>(o.domain_id) : 201 + static_cast<uint32_t>(getpid() % 30);
  SELENE_THROW_UNLESS(domain <= 230, "bench dds: DDS domain {} out of range [0, 230]", domain);
  // a peer that dies must not take us with it when we write to it
  std::signal(SIGPIPE, SIG_IGN);
  nlohmann::json rates = nlohmann::json::array();
  for (size_t i = 0; i < o.rates_hz.size(); ++i)
    rates.push_back(RunRate(o.rates_hz[i], o, domain, static_cast<int>(i)));
  return {
      {"seconds", o.seconds},
      {"publish_hz", o.publish_hz},
      {"domain_id", domain},
      {"peer", "a separate process with its own participant, on loopback"},
      {"vehicle", "kinematic chassis: the latched command is its velocity in that tick"},
      {"telemetry", "odometry, /tf and /clock every tick"},
      {"clock", "CLOCK_MONOTONIC in both processes"},
      {"rates", rates},
  };
}

int BenchDdsPeer(const BenchDdsPeerOptions& o) {
  io::DdsConfig config;
  SELENE_THROW_UNLESS(o.domain_id >= 0 && o.domain_id <= 230, "--domain {}: expected 0..230", o.domain_id);
  SELENE_THROW_UNLESS(std::isfinite(o.publish_hz) && o.publish_hz >= 1 && o.publish_hz <= 1000,
                      "--publish-hz {}: expected 1 <= rate <= 1000 Hz", o.publish_hz);
  SELENE_THROW_UNLESS(std::isfinite(o.seconds) && o.seconds > 0 && o.seconds <= 3600,
                      "--seconds {}: expected 0 < seconds <= 3600", o.seconds);
  config.domain_id = static_cast<uint32_t>(o.domain_id);
  config.ns = o.ns;
  io::DdsParticipant participant(config);
  const dds_entity_t p = participant.handle();
  PeerLog log;
  log.published.reserve(static_cast<size_t>(o.publish_hz * o.seconds * 2) + 16);

  // ROS 2's teleop publisher: reliable, keep-last 10
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_entity_t cmd =
      dds_create_writer(p, Topic(p, &geometry_msgs_msg_dds__Twist__desc, io::RosTopic(o.ns, "cmd_vel")), q, nullptr);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(cmd > 0, "bench dds peer: DDS writer on cmd_vel: {}", dds_strretcode(cmd));
  const dds_entity_t readers[3] = {
      Reader(p, Topic(p, &nav_msgs_msg_dds__Odometry__desc, io::RosTopic(o.ns, "odom")), true, 100, &OnOdom, &log),
      Reader(p, Topic(p, &rosgraph_msgs_msg_dds__Clock__desc, "rt/clock"), false, 1, &OnClock, &log),
      Reader(p, Topic(p, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf"), true, 100, &OnTf, &log),
  };
  const auto matched = [&] {
    dds_publication_matched_status_t w;
    if (dds_get_publication_matched_status(cmd, &w) != 0 || w.current_count == 0) return false;
    for (const dds_entity_t r : readers) {
      dds_subscription_matched_status_t s;
      if (dds_get_subscription_matched_status(r, &s) != 0 || s.current_count == 0) return false;
    }
    return true;
  };
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!matched() && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  SELENE_THROW_UNLESS(matched(), "bench dds peer: no match with Selene on DDS domain {} (namespace '{}') in 10 s",
                      o.domain_id, o.ns);
  std::cout << "ready" << std::endl;
  SELENE_THROW_UNLESS(ReadLine() == "go", "bench dds peer: expected 'go' on stdin");

  // random intervals, so that commands fall at every phase of the loop's tick
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> gap(0.5 / o.publish_hz, 1.5 / o.publish_hz);
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(o.seconds);
  auto next = start;
  for (int64_t seq = 0; next < end; ++seq) {
    std::this_thread::sleep_until(next);
    geometry_msgs_msg_dds__Twist_ t{};
    t.linear.x = DdsBenchValue(seq);
    const int64_t now = SteadyNs();
    const dds_return_t rc = dds_write(cmd, &t);
    SELENE_THROW_UNLESS(rc == DDS_RETCODE_OK, "bench dds peer: DDS write on cmd_vel: {}", dds_strretcode(rc));
    {
      std::lock_guard<std::mutex> lock(log.mutex);
      log.published.push_back({seq, now});
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(gap(rng)));
  }
  std::cout << "done" << std::endl;
  SELENE_THROW_UNLESS(ReadLine() == "end", "bench dds peer: expected 'end' on stdin");
  for (const dds_entity_t r : readers) dds_set_listener(r, nullptr);  // no more arrivals while we write
  std::lock_guard<std::mutex> lock(log.mutex);
  std::string out;
  for (const auto& [seq, t] : log.published) out += fmt::format("P {} {}\n", seq, t);
  for (const auto& [vx, r] : log.odom) out += fmt::format("O {} {} {}\n", vx, r[0], r[1]);
  for (const auto& r : log.clock) out += fmt::format("C {} {}\n", r[0], r[1]);
  for (const auto& r : log.tf) out += fmt::format("T {} {}\n", r[0], r[1]);
  std::cout << out << std::flush;
  return 0;
}

}  // namespace selene::bench
