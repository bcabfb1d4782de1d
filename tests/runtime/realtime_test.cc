#include "selene/runtime/realtime.h"

#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace selene {
namespace {

TEST(Realtime, NothingAskedNothingDone) {
  const RealtimeOutcome o = ApplyRealtimeSettings({});
  EXPECT_FALSE(o.fifo);
  EXPECT_FALSE(o.pinned);
  EXPECT_FALSE(o.memory_locked);
  EXPECT_TRUE(o.warnings.empty());
}

// A CPU the machine does not have is refused with a warning, not a failure.
TEST(Realtime, RefusedSettingsAreWarningsNotFailures) {
  RealtimeOutcome o;
  std::thread t([&] { o = ApplyRealtimeSettings({.fifo_priority = 0, .cpu = 1000, .lock_memory = false}); });
  t.join();
  EXPECT_FALSE(o.pinned);
  ASSERT_EQ(o.warnings.size(), 1u);
  EXPECT_EQ(o.warnings[0].rfind("cannot pin the loop to CPU 1000", 0), 0u) << o.warnings[0];
}

// The calling thread's CPUs as the kernel reports them, two ways:
// sched_getaffinity, and /proc/self/task/TID/status's Cpus_allowed_list.
std::set<int> Affinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return {};
  std::set<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.insert(c);
  return cpus;
}

std::string CpusAllowedList() {
  std::ifstream in("/proc/self/task/" + std::to_string(gettid()) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("Cpus_allowed_list:", 0) == 0) return line.substr(line.find_first_not_of(" \t", 18));
  return "?";
}

// Pinning takes effect on the calling thread, as the kernel reports it; a
// refusal names the kernel's own reason. The CPU asked for is the highest
// one this process may use (not CPU 0, so a pin that always lands on 0, or
// leaves every allowed CPU, is told apart; with one CPU allowed it cannot
// be), and whether the kernel accepts it is found first by asking it
// directly on a thread of its own.
TEST(Realtime, PinningTakesEffectOrNamesTheKernelsReason) {
  const std::set<int> allowed = Affinity();
  ASSERT_FALSE(allowed.empty());
  const int cpu = *allowed.rbegin();
  int direct = 0;
  std::thread probe([&] {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    direct = sched_setaffinity(0, sizeof(set), &set) == 0 ? 0 : errno;
  });
  probe.join();
  RealtimeOutcome o;
  std::set<int> after;
  std::string listed;
  std::thread t([&] {
    o = ApplyRealtimeSettings({.fifo_priority = 0, .cpu = cpu, .lock_memory = false});
    after = Affinity();
    listed = CpusAllowedList();
  });
  t.join();
  std::printf("allowed CPUs %zu (highest %d); pinned %d, thread's Cpus_allowed_list after: %s\n", allowed.size(), cpu,
              o.pinned, listed.c_str());
  if (direct == 0) {
    EXPECT_TRUE(o.pinned);
    EXPECT_TRUE(o.warnings.empty()) << o.warnings[0];
    EXPECT_EQ(after, std::set<int>{cpu});
    EXPECT_EQ(listed, std::to_string(cpu));
  } else {
    EXPECT_FALSE(o.pinned);
    ASSERT_EQ(o.warnings.size(), 1u);
    EXPECT_EQ(o.warnings[0], "cannot pin the loop to CPU " + std::to_string(cpu) + " (" + std::strerror(direct) + ")");
    EXPECT_EQ(after, allowed);  // left as it was
  }
  EXPECT_EQ(Affinity(), allowed);  // the test's own thread is not touched
}

}  // namespace
}  // namespace selene
