// Where the rover's velocity commands come from in a run, behind one
// interface: a plan or a recording replayed on the simulated clock, the
// pilot, the operator's console (selene drive), CAN (SocketCAN, validated on
// its own thread), DDS (geometry_msgs/Twist) or a lockstep controller over DDS
// (geometry_msgs/TwistStamped, one command per tick). One is chosen per run by
// MakeCommandSource (a lockstep one by RunScenario itself), and every one goes through the same watchdog: the tick
// applies the newest command while it is at most io.command_watchdog_s old by
// its source's clock, and a stop after that (counted once per lapse).
//
// The tick (session/run.cc) latches one command, advances the models with
// it, and publishes:
//   const LatchedCommand cmd = watchdog.Latch(source->Newest(t_s, rover));
//   mission.Step(tick, cmd.cmd);
//   Publish(tick, cmd);
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "selene/io/command_validation.h"
#include "selene/io/dds.h"
#include "selene/io/socketcan.h"
#include "selene/runtime/latency_histogram.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::session {

// The newest command a source holds, by the source's own clock (seconds:
// the simulated clock for a plan, the pilot and the console's link, the
// steady clock for DDS, the kernel's wall clock for CAN).
struct SourceCommand {
  vehicle::VelocityCommand cmd;
  double arrival_s = -1;  // when the newest command arrived (-1: none yet)
  double now_s = 0;       // the source's clock at this latch
  bool stop = false;      // the source itself asks for a stop now (CAN safe stop, e-stop, timeout)
};

class CommandSource {
 public:
  virtual ~CommandSource() = default;
  // "plan:FILE", "dds:rt/cmd_vel", "can:vcan0", "console", "pilot".
  virtual std::string name() const = 0;
  // The watchdog time this source's commands live for: io.dds.watchdog_ms
  // for DDS and a replayed trace, 1 s for the console (it sends every
  // 100 ms over a jittery link), none for CAN (the validator's own command
  // timeout, from the rules, asks for the stop) and the pilot.
  virtual double watchdog_s() const = 0;
  // The newest command at the tick of simulated time t_s (rover: the
  // multibody rover's state, or null). Once per tick, on the sim thread;
  // never blocks.
  virtual SourceCommand Newest(double t_s, const vehicle::RoverState* rover) = 0;
};

// What the tick applies.
struct LatchedCommand {
  vehicle::VelocityCommand cmd;  // zero unless fresh
  bool fresh = false;            // a command within the watchdog time, and no stop asked
  double age_s = -1;             // since the newest command (-1: none yet)
};

class Watchdog {
 public:
  explicit Watchdog(double timeout_s) : timeout_s_(timeout_s) {}  // infinity: none
  LatchedCommand Latch(const SourceCommand& c);
  // Times the watchdog (or the source's own stop) brought the rover to a
  // stop after a fresh command.
  uint64_t stops() const { return stops_; }
  double timeout_s() const { return timeout_s_; }

 private:
  double timeout_s_;
  bool was_fresh_ = false;
  uint64_t stops_ = 0;
};

// A velocity command at a time: a plan's line, or a recorded Twist.
struct TimedCommand {
  double t_s = 0, v = 0, w = 0;
};
// A plan: "t_s,linear_m_s,yaw_rate_rad_s" lines, times non-decreasing from
// 0; '#' comments and one header line before the first command are
// skipped. Errors name file:line.
std::vector<TimedCommand> ReadPlan(const std::filesystem::path& file);
// A plan (.csv) or the Twist channel of an MCAP recording, its times
// counted from the first command. Throws selene::Error naming the file.
std::vector<TimedCommand> ReadCommandTrace(const std::filesystem::path& file);

// CAN: a thread of its own receives and validates the frames (stamped by
// the kernel's wall clock) and sends what the tick queued, so that a flood
// on the bus never costs the sim thread; the tick reads the validator's
// newest state from a hand-off box.
class CanLink {
 public:
  CanLink(const std::string& interface, const io::SocketCanOptions& options, const io::ValidationRules& rules);
  ~CanLink();
  CanLink(const CanLink&) = delete;
  CanLink& operator=(const CanLink&) = delete;

  // What the validator holds, as of its thread's last pass.
  struct State {
    io::ValidatedCommand command;
    double now_s = 0;               // the wall clock at that pass
    uint64_t violations = 0;        // validator total
    io::ValidationRule last_rule = io::ValidationRule::kMalformed;
  };
  State state() const;
  // From the sim thread: queued for the CAN thread to send (a full queue
  // drops the frame and counts it). Never blocks.
  void Send(const io::CanFrame& frame);
  // After Stop: the counters and the validator's report.
  void Stop();
  const io::SocketCanStats& stats() const;
  io::ValidationReport report() const;
  uint64_t send_queue_dropped() const;
  const std::string& interface() const;
  const io::CommandValidator& validator() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The operator's console in selene drive: the newest command that has come
// up the link, by the simulated clock.
using ConsoleFn = std::function<SourceCommand(double t_s)>;
using PilotFn = std::function<std::pair<double, double>(double, const vehicle::RoverState&)>;

// Lockstep co-simulation (io.dds.lockstep): a controller answers every tick.
// Tick k runs from simulated time t_k = k * step to t_k + step; its
// command is the geometry_msgs/TwistStamped whose header stamp is t_k
// exactly (the stamp of the odometry that the tick before published, or
// 0 for the first). Newest waits for it, up to the timeout, and takes
// nothing else: a command stamped before t_k (stale: a tick that has
// run), after it (ahead: the controller may not run ahead of the
// simulation), at no tick's time, or with a value that is not finite or
// beyond the limits is rejected, counted and logged (the first few), and
// the wait goes on. No command within the timeout throws selene::Error
// naming the tick, its time, the topic and the wait; a stop request
// (*halt) during a wait throws LockstepHalted. Runs on the sim thread.
class LockstepHalted : public std::exception {
 public:
  const char* what() const noexcept override { return "lockstep: the run was stopped during a wait"; }
};

struct LockstepStats {
  uint64_t accepted = 0;  // ticks that got their command
  uint64_t stale = 0, ahead = 0, off_tick = 0, invalid = 0;  // rejected, by reason
  LatencyHistogram wait_ns;  // from the start of each tick's wait to its command
  std::string last_rejection;
  bool timed_out = false;
  uint64_t rejected() const { return stale + ahead + off_tick + invalid; }
};

class LockstepSource final : public CommandSource {
 public:
  // reader and halt outlive the source; step_ns: the tick (> 0); timeout_s > 0.
  LockstepSource(io::DdsStampedCommandReader* reader, std::string topic, int64_t step_ns, double timeout_s,
                 const io::CommandLimits& limits, const std::atomic<bool>* halt);
  std::string name() const override { return "lockstep:" + topic_; }
  // none: a tick waits for its own command
  double watchdog_s() const override;
  SourceCommand Newest(double t_s, const vehicle::RoverState* rover) override;
  // Before the first tick: waits up to connect_s for a controller, a
  // writer on the command topic and a reader of odometry elsewhere
  // (odometry_readers() > 0); throws selene::Error naming what is missing.
  void AwaitController(double connect_s, const std::function<uint32_t()>& odometry_readers,
                       const std::string& odom_topic);
  const LockstepStats& stats() const { return stats_; }
  double timeout_s() const { return timeout_s_; }

 private:
  // Why a command is not the tick's (tick_ns: the tick's time, counted);
  // empty: it is.
  std::string Rejection(const io::StampedTwist& c, int64_t tick_ns);
  io::DdsStampedCommandReader* reader_;
  std::string topic_;
  int64_t step_ns_;
  double timeout_s_;
  io::CommandLimits limits_;
  const std::atomic<bool>* halt_;
  LockstepStats stats_;
  int logged_ = 0;
};

// The inputs a run has; MakeCommandSource picks one, first of: the pilot,
// a replayed trace (a replay, a plan, rover.command_file), the console, CAN,
// DDS. Null when the run has none.
struct CommandInputs {
  PilotFn pilot;
  std::vector<TimedCommand> trace;
  std::string trace_name;
  ConsoleFn console;
  CanLink* can = nullptr;
  io::DdsCommandSource* dds = nullptr;  // constructed with no watchdog of its own
  std::string dds_topic;
  double watchdog_s = 0.25;  // io.dds.watchdog_ms: DDS and a replayed trace
};
std::unique_ptr<CommandSource> MakeCommandSource(const CommandInputs& inputs);

}  // namespace selene::session
