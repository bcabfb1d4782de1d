#include "session/command_source.h"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "selene/io/mcap.h"
#include "selene/runtime/check.h"
#include "selene/runtime/handoff.h"
#include "selene/runtime/log.h"

namespace selene::session {

constexpr double kNoWatchdog = std::numeric_limits<double>::infinity();

LatchedCommand Watchdog::Latch(const SourceCommand& c) {
  LatchedCommand l;
  l.age_s = c.arrival_s < 0 ? -1 : c.now_s - c.arrival_s;
  l.fresh = !c.stop && c.arrival_s >= 0 && l.age_s <= timeout_s_;
  if (l.fresh) l.cmd = c.cmd;
  if (was_fresh_ && !l.fresh) ++stops_;
  was_fresh_ = l.fresh;
  return l;
}

std::vector<TimedCommand> ReadPlan(const std::filesystem::path& file) {
  std::ifstream in(file);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: plan not found", file.string());
  std::vector<TimedCommand> out;
  std::string line;
  int n = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++n;
    // comments, and a header line before the first command
    if (line.empty() || line[0] == '#' || (out.empty() && !header_seen && line.find_first_of("0123456789") != 0 &&
                                           line[0] != '-' && (header_seen = true)))
      continue;
    TimedCommand r{};
    char c1 = 0, c2 = 0;
    std::istringstream is(line);
    if (!(is >> r.t_s >> c1 >> r.v >> c2 >> r.w) || c1 != ',' || c2 != ',' || !std::isfinite(r.t_s) ||
        !std::isfinite(r.v) || !std::isfinite(r.w))
      throw Error(fmt::format("{}:{}: expected t_s,linear_m_s,yaw_rate_rad_s, got '{}'", file.string(), n, line));
    SELENE_THROW_UNLESS(r.t_s >= 0 && (out.empty() || r.t_s >= out.back().t_s), "{}:{}: time {} s goes backwards",
                        file.string(), n, r.t_s);
    out.push_back(r);
  }
  return out;
}

std::vector<TimedCommand> ReadCommandTrace(const std::filesystem::path& file) {
  std::vector<TimedCommand> out;
  if (file.extension() == ".csv") {
    out = ReadPlan(file);
  } else {
    for (const io::RecordedTwist& t : io::ReadMcapTwists(file)) {
      SELENE_THROW_UNLESS(t.error.empty(), "{}", t.error);
      out.push_back({t.log_time_s, t.linear_x, t.angular_z});
    }
  }
  SELENE_THROW_UNLESS(!out.empty(), "{}: no velocity commands to replay", file.string());
  const double t0 = out.front().t_s;
  for (auto& r : out) r.t_s -= t0;
  return out;
}

// ---- CAN link ---------------------------------------------------------------

struct CanLink::Impl {
  Impl(const std::string& i, const io::SocketCanOptions& o, const io::ValidationRules& rules)
      : interface(i), can(i, o), validator(rules) {}
  std::string interface;
  io::SocketCan can;
  io::CommandValidator validator;  // the CAN thread's, read by others after Stop
  TryLockBox<State> box;
  SpscQueue<io::CanFrame> to_send{1024};
  std::atomic<uint64_t> send_dropped{0};
  std::atomic<bool> stop{false};
  std::thread thread;

  static double WallNow() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  }
  void Run() {
    std::array<io::CanFrame, io::SocketCan::kMaxBatch> rx;
    std::array<io::CanFrame, io::SocketCan::kMaxBatch> tx;
    while (!stop.load(std::memory_order_relaxed)) {
      // the kernel stamps frames with the real-time clock: validate against
      // it, read after each batch has arrived (so that no frame of it reads
      // as stamped in the future)
      size_t received = 0;
      for (int b = 0; b < 64; ++b) {
        const size_t n = can.ReceiveBatch(rx.data(), rx.size());
        if (n == 0) break;
        received += n;
        const double now = WallNow();
        for (size_t k = 0; k < n; ++k) validator.OnFrame(rx[k], now);
      }
      size_t queued = 0;
      while (queued < tx.size() && to_send.TryPop(&tx[queued])) ++queued;
      for (size_t sent = 0; sent < queued;) {
        const size_t n = can.SendBatch(tx.data() + sent, queued - sent);
        if (n == 0) break;  // the interface cannot take more now: counted by SocketCan
        sent += n;
      }
      can.Recover();
      const double now = WallNow();
      validator.Tick(now);
      box.Set({validator.command(), now, validator.total(), validator.last_rule()});
      // idle: a frame waits at most 1 ms (commands come every 20 ms)
      if (received == 0 && queued == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
};

CanLink::CanLink(const std::string& interface, const io::SocketCanOptions& options, const io::ValidationRules& rules)
    : impl_(std::make_unique<Impl>(interface, options, rules)) {
  impl_->thread = std::thread([this] { impl_->Run(); });
}

CanLink::~CanLink() { Stop(); }

void CanLink::Stop() {
  if (!impl_->thread.joinable()) return;
  impl_->stop.store(true);
  impl_->thread.join();
  // what the kernel dropped after the last frame read carries no
  // SO_RXQ_OVFL: ask for its count once more
  impl_->can.RefreshKernelDrops();
}

CanLink::State CanLink::state() const {
  State s;
  if (!impl_->box.TryGet(&s)) s = impl_->box.Get();  // the CAN thread holds it only for a copy
  return s;
}

void CanLink::Send(const io::CanFrame& frame) {
  if (!impl_->to_send.TryPush(frame)) impl_->send_dropped.fetch_add(1, std::memory_order_relaxed);
}

const io::SocketCanStats& CanLink::stats() const { return impl_->can.stats(); }
io::ValidationReport CanLink::report() const { return impl_->validator.Report(); }
uint64_t CanLink::send_queue_dropped() const { return impl_->send_dropped.load(); }
const std::string& CanLink::interface() const { return impl_->interface; }
const io::CommandValidator& CanLink::validator() const { return impl_->validator; }

// ---- the sources --------------------------------------------------------------

namespace {

// A trace replayed by the simulated clock.
class TraceSource final : public CommandSource {
 public:
  TraceSource(std::vector<TimedCommand> trace, std::string name, double watchdog_s)
      : trace_(std::move(trace)), name_(std::move(name)), watchdog_s_(watchdog_s) {}
  std::string name() const override { return name_; }
  double watchdog_s() const override { return watchdog_s_; }
  SourceCommand Newest(double t_s, const vehicle::RoverState*) override {
    // (a time written in decimals may read a hair after the tick it was given at)
    while (next_ < trace_.size() && trace_[next_].t_s <= t_s + 1e-6) ++next_;
    SourceCommand c;
    c.now_s = t_s;
    if (next_ > 0) {
      const TimedCommand& r = trace_[next_ - 1];
      c.cmd = {r.v, r.w};
      c.arrival_s = r.t_s;
    }
    return c;
  }

 private:
  std::vector<TimedCommand> trace_;
  size_t next_ = 0;
  std::string name_;
  double watchdog_s_;
};

class PilotSource final : public CommandSource {
 public:
  explicit PilotSource(PilotFn pilot) : pilot_(std::move(pilot)) {}
  std::string name() const override { return "pilot"; }
  double watchdog_s() const override { return kNoWatchdog; }
  SourceCommand Newest(double t_s, const vehicle::RoverState* rover) override {
    SourceCommand c;
    c.now_s = c.arrival_s = t_s;
    if (rover != nullptr) {
      const auto [v, w] = pilot_(t_s, *rover);
      c.cmd = {v, w};
    }
    return c;
  }

 private:
  PilotFn pilot_;
};

class ConsoleSource final : public CommandSource {
 public:
  explicit ConsoleSource(ConsoleFn console) : console_(std::move(console)) {}
  std::string name() const override { return "console"; }
  double watchdog_s() const override { return 1.0; }
  SourceCommand Newest(double t_s, const vehicle::RoverState*) override { return console_(t_s); }

 private:
  ConsoleFn console_;
};

class CanSource final : public CommandSource {
 public:
  explicit CanSource(CanLink* can) : can_(can) {}
  std::string name() const override { return "can:" + can_->interface(); }
  double watchdog_s() const override { return kNoWatchdog; }
  SourceCommand Newest(double, const vehicle::RoverState*) override {
    const CanLink::State s = can_->state();
    SourceCommand c;
    c.now_s = s.now_s;
    // the validator applies the rules' command timeout, arming and the
    // e-stop: its command is either fresh now or a stop
    c.stop = !s.command.fresh || s.command.safe_stop;
    if (!c.stop) {
      c.cmd = {s.command.linear_velocity, s.command.yaw_rate};
      c.arrival_s = s.now_s;
    }
    return c;
  }

 private:
  CanLink* can_;
};

class DdsSource final : public CommandSource {
 public:
  DdsSource(io::DdsCommandSource* dds, std::string topic, double watchdog_s)
      : dds_(dds), topic_(std::move(topic)), watchdog_s_(watchdog_s) {}
  std::string name() const override { return "dds:" + topic_; }
  double watchdog_s() const override { return watchdog_s_; }
  SourceCommand Newest(double, const vehicle::RoverState*) override {
    const double now = io::CommandClockSeconds();
    const io::LatchedCommand l = dds_->Latch(now);  // its own watchdog is off: the newest valid command
    SourceCommand c;
    c.now_s = now;
    if (l.age_s >= 0) {
      c.cmd = {l.v, l.w};
      c.arrival_s = now - l.age_s;
    }
    return c;
  }

 private:
  io::DdsCommandSource* dds_;
  std::string topic_;
  double watchdog_s_;
};

}  // namespace

// ---- lockstep ---------------------------------------------------------------------

namespace {

// Simulated nanoseconds as seconds, shortest form ("0.12").
std::string Seconds(int64_t ns) { return fmt::format("{}", static_cast<double>(ns) / 1e9); }

// The first few rejections are logged, the rest only counted.
constexpr int kLoggedRejections = 5;

}  // namespace

LockstepSource::LockstepSource(io::DdsStampedCommandReader* reader, std::string topic, int64_t step_ns,
                               double timeout_s, const io::CommandLimits& limits, const std::atomic<bool>* halt)
    : reader_(reader), topic_(std::move(topic)), step_ns_(step_ns), timeout_s_(timeout_s), limits_(limits),
      halt_(halt) {
  SELENE_DEMAND(reader_ != nullptr && step_ns_ > 0);
  SELENE_THROW_UNLESS(timeout_s_ > 0 && std::isfinite(timeout_s_), "lockstep timeout {} s must be > 0", timeout_s_);
}

double LockstepSource::watchdog_s() const { return kNoWatchdog; }

std::string LockstepSource::Rejection(const io::StampedTwist& c, int64_t tick_ns) {
  if (c.nanosec >= 1'000'000'000u) {
    ++stats_.invalid;
    return fmt::format("header.stamp.nanosec = {}, not below 1000000000", c.nanosec);
  }
  const int64_t ns = static_cast<int64_t>(c.sec) * 1'000'000'000 + c.nanosec;
  if (ns != tick_ns) {
    const bool on_tick = ns >= 0 && ns % step_ns_ == 0;
    const std::string stamp = fmt::format("stamped {} s", Seconds(ns));
    if (!on_tick) {
      ++stats_.off_tick;
      return fmt::format("{}, the time of no tick (ticks are {} s apart, from 0)", stamp, Seconds(step_ns_));
    }
    if (ns < tick_ns) {
      ++stats_.stale;
      return fmt::format("{}, for tick {}, which has run: stale", stamp, ns / step_ns_);
    }
    ++stats_.ahead;
    return fmt::format("{}, for tick {}, {} ahead: a tick takes only the command stamped with its own time", stamp,
                       ns / step_ns_, (ns - tick_ns) / step_ns_ == 1 ? std::string("one tick")
                                                                      : fmt::format("{} ticks", (ns - tick_ns) / step_ns_));
  }
  if (std::string why = io::TwistRejection(c.twist, limits_); !why.empty()) {
    ++stats_.invalid;
    return why;
  }
  return {};
}

SourceCommand LockstepSource::Newest(double t_s, const vehicle::RoverState*) {
  const int64_t tick_ns = std::llround(t_s * 1e9);
  const int64_t tick = tick_ns / step_ns_;
  const double start = io::CommandClockSeconds();
  const uint64_t rejected_before = stats_.rejected();
  for (;;) {
    if (halt_ != nullptr && halt_->load(std::memory_order_relaxed)) throw LockstepHalted();
    const double waited = io::CommandClockSeconds() - start;
    if (waited >= timeout_s_) {
      stats_.timed_out = true;
      const uint64_t rejected = stats_.rejected() - rejected_before;
      throw Error(fmt::format(
          "lockstep: no command for tick {} (t = {} s) on {} within {} s (io.dds.lockstep_timeout_s); {}{}", tick,
          Seconds(tick_ns), topic_, timeout_s_,
          tick == 0 ? std::string("no tick was answered") : fmt::format("ticks 0 to {} were answered", tick - 1),
          rejected > 0 ? fmt::format("; {} commands rejected during the wait, the last: {}", rejected,
                                     stats_.last_rejection)
                       : std::string()));
    }
    // in slices, so that a stop request ends a long wait soon
    io::StampedTwist c;
    if (!reader_->Next(std::min(0.05, timeout_s_ - waited), &c)) continue;
    std::string why = Rejection(c, tick_ns);
    if (!why.empty()) {
      stats_.last_rejection = fmt::format("tick {} (t = {} s) rejected a command: {}", tick, Seconds(tick_ns), why);
      if (logged_ < kLoggedRejections) {
        ++logged_;
        log::Warn("lockstep: {}{}", stats_.last_rejection,
                  logged_ == kLoggedRejections ? " (further rejections are only counted: report.json, lockstep)" : "");
      }
      continue;
    }
    ++stats_.accepted;
    stats_.wait_ns.Record(std::llround((io::CommandClockSeconds() - start) * 1e9));
    SourceCommand out;
    out.cmd = {c.twist[0], c.twist[5]};
    out.now_s = out.arrival_s = t_s;
    return out;
  }
}

void LockstepSource::AwaitController(double connect_s, const std::function<uint32_t()>& odometry_readers,
                                     const std::string& odom_topic) {
  const double start = io::CommandClockSeconds();
  for (;;) {
    const bool writer = reader_->writers() > 0, odometry = odometry_readers() > 0;
    if (writer && odometry) return;
    if (halt_ != nullptr && halt_->load(std::memory_order_relaxed)) throw LockstepHalted();
    if (io::CommandClockSeconds() - start >= connect_s) {
      std::string missing;
      if (!writer) missing = fmt::format("no writer of geometry_msgs/msg/TwistStamped on {}", topic_);
      if (!odometry)
        missing += fmt::format("{}no reader of nav_msgs/msg/Odometry on {} outside Selene", writer ? "" : " and ",
                               odom_topic);
      stats_.timed_out = true;
      throw Error(fmt::format("lockstep: no controller within {} s (io.dds.lockstep_connect_s): {}", connect_s,
                              missing));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

std::unique_ptr<CommandSource> MakeCommandSource(const CommandInputs& in) {
  if (in.pilot) return std::make_unique<PilotSource>(in.pilot);
  if (!in.trace.empty()) return std::make_unique<TraceSource>(in.trace, "plan:" + in.trace_name, in.watchdog_s);
  if (in.console) return std::make_unique<ConsoleSource>(in.console);
  if (in.can != nullptr) return std::make_unique<CanSource>(in.can);
  if (in.dds != nullptr) return std::make_unique<DdsSource>(in.dds, in.dds_topic, in.watchdog_s);
  return nullptr;
}

}  // namespace selene::session
