#include "selene/runtime/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

#include "selene/runtime/log.h"

namespace selene {

RealtimeOutcome ApplyRealtimeSettings(const RealtimeSettings& s) {
  RealtimeOutcome out;
  if (s.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      out.memory_locked = true;
    } else {
      out.warnings.push_back(fmt::format("mlockall failed ({}): pages may be swapped or faulted in the loop",
                                         std::strerror(errno)));
    }
  }
  if (s.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(s.cpu, &set);
    const int rc = s.cpu < CPU_SETSIZE ? pthread_setaffinity_np(pthread_self(), sizeof(set), &set) : EINVAL;
    if (rc == 0) {
      out.pinned = true;
    } else {
      out.warnings.push_back(fmt::format("cannot pin the loop to CPU {} ({})", s.cpu, std::strerror(rc)));
    }
  }
  if (s.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = s.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      out.fifo = true;
    } else {
      out.warnings.push_back(fmt::format(
          "SCHED_FIFO priority {} refused ({}): running with the normal scheduler; grant CAP_SYS_NICE or an "
          "rtprio limit for lower jitter",
          s.fifo_priority, std::strerror(rc)));
    }
  }
  for (const auto& w : out.warnings) log::Warn("{}", w);
  return out;
}

}  // namespace selene
