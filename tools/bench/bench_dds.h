// `selene bench dds`: command and telemetry latency over DDS on loopback.
//
// A peer in a process of its own (a ROS 2 node is one; two participants of
// one Cyclone domain in one process would talk without the loopback
// socket) publishes geometry_msgs/Twist on cmd_vel at random intervals
// around --publish-hz, each with a linear.x of its own that encodes its
// sequence number, and subscribes to odom, /clock and /tf. The loop runs
// on the wall clock (FixedRateLoop, real time) at each rate in turn:
// latch (DdsCommandSource), advance a kinematic chassis that takes the
// latched command as its velocity in that tick, publish (DdsTelemetrySink:
// odometry and /tf every tick, /clock every tick). Every time is
// CLOCK_MONOTONIC (steady_clock) in both processes, never a DDS source
// timestamp (those are the realtime clock).
//
// Per rate: publish -> arrival in Selene's reader, publish -> the tick that
// latches it (and how late in that tick, past its deadline), publish -> the
// first odometry at the peer whose twist carries it, and the delivery of
// odometry, /clock and /tf (the loop's push -> arrival at the peer), each
// as count, p50, p99 and max in us; and whether the goal holds: latched
// within one tick + 200 us at p99.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace selene::bench {

struct BenchDdsOptions {
  std::vector<double> rates_hz = {100.0, 1000.0};
  double seconds = 10.0;       // of publishing, per rate
  double publish_hz = 50.0;    // the peer's mean command rate
  double spin_us = 150.0;      // the loop's busy-wait before each deadline (loop.spin_us's default)
  int domain_id = -1;          // -1: one of 201..230 from the process id (tests use 1..200)
  // The command line that runs the peer: this binary and the words before
  // the peer's own options ("/proc/self/exe", "bench", "dds-peer").
  std::vector<std::string> peer_command;
};

// Runs the loop at each rate against a peer process; throws selene::Error
// on bad options or a peer that does not start, match or report.
nlohmann::json BenchDds(const BenchDdsOptions& options);

struct BenchDdsPeerOptions {
  int domain_id = 0;
  std::string ns;
  double publish_hz = 50.0;
  double seconds = 10.0;
  unsigned seed = 1;
};

// The peer's side (its own process): matches, says "ready" on stdout, waits
// for "go" on stdin, publishes, says "done", waits for "end", then writes
// every publish and arrival time on stdout. Returns the exit code.
int BenchDdsPeer(const BenchDdsPeerOptions& options);

// The linear.x of command seq (0, 1, ...) and back (-1: not a command of
// the benchmark, e.g. the stop the watchdog gives).
double DdsBenchValue(int64_t seq);
int64_t DdsBenchSeq(double linear_x);

}  // namespace selene::bench
