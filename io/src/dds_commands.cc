#include "selene/io/dds.h"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "ros2.h"
#include "ros2_schemas.h"
#include "selene/io/mcap.h"
#include "selene.h"
#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"
#include "selene/runtime/log.h"
#include "selene/runtime/handoff.h"
#include "dds_internal.h"

// Commands in: the Twist command source and the stamped (lockstep) reader.
namespace selene::io {

using namespace dds_internal;

// ---- command source --------------------------------------------------------

std::string TwistRejection(const TwistValues& f, const CommandLimits& limits) {
  static const char* kNames[6] = {"linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z"};
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(f[i])) return fmt::format("{} = {}", kNames[i], f[i]);
  if (std::abs(f[0]) > limits.max_linear_m_s)
    return fmt::format("linear.x = {} m/s beyond +-{}", f[0], limits.max_linear_m_s);
  if (std::abs(f[1]) > limits.max_linear_m_s)
    return fmt::format("linear.y = {} m/s beyond +-{}", f[1], limits.max_linear_m_s);
  if (std::abs(f[5]) > limits.max_angular_rad_s)
    return fmt::format("angular.z = {} rad/s beyond +-{}", f[5], limits.max_angular_rad_s);
  return {};
}

struct DdsCommandSource::Impl {
  struct Valid {
    double v = 0, w = 0, arrival_s = -1;
  };
  CommandLimits limits;
  double watchdog_s = 0.25;
  dds_entity_t topic = 0, reader = 0;
  dds_listener_t* listener = nullptr;
  TryLockBox<Valid> newest;
  std::atomic<uint64_t> received{0}, rejected{0};
  uint64_t watchdog_stops = 0;
  bool was_fresh = false;
  mutable std::mutex reason_mutex;
  std::string reason;
  std::unique_ptr<CommandValidator> validator;  // guarded by reason_mutex

  // On Cyclone's listener thread, for reader rd (the member `reader` may not
  // be assigned yet: the listener can run before dds_create_reader returns).
  void OnData(dds_entity_t rd) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_take(rd, samples, infos, 16, 16);
      if (n <= 0) break;
      for (int k = 0; k < n; ++k) {
        if (!infos[k].valid_data) continue;
        ++received;
        const auto* t = static_cast<const geometry_msgs_msg_dds__Twist_*>(samples[k]);
        const TwistValues f = {t->linear.x, t->linear.y, t->linear.z, t->angular.x, t->angular.y, t->angular.z};
        std::string why = TwistRejection(f, limits);
        if (!why.empty()) {
          ++rejected;
          std::lock_guard<std::mutex> lock(reason_mutex);
          reason = std::move(why);
          continue;
        }
        newest.Set({t->linear.x, t->angular.z, SteadySeconds()});
        if (validator) {
          const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
          const double stamp = infos[k].source_timestamp > 0 ? 1e-9 * static_cast<double>(infos[k].source_timestamp) : now;
          std::lock_guard<std::mutex> lock(reason_mutex);
          validator->OnVelocityCommand(t->linear.x, t->angular.z, stamp, now, 0);
        }
      }
      dds_return_loan(rd, samples, n);
    }
  }
  static void OnDataAvailable(dds_entity_t rd, void* arg) { static_cast<Impl*>(arg)->OnData(rd); }
};

DdsCommandSource::DdsCommandSource(DdsParticipant& p, const std::string& topic, const CommandLimits& limits,
                                   double watchdog_s, const ValidationRules* rules)
    : impl_(std::make_unique<Impl>()) {
  if (rules) {
    ValidationRules r = *rules;
    r.require_armed = false;  // ROS 2 teleop has no arming
    impl_->validator = std::make_unique<CommandValidator>(r);
  }
  SELENE_THROW_UNLESS(watchdog_s > 0 && watchdog_s <= 60, "command watchdog {} s must lie in (0, 60]", watchdog_s);
  SELENE_THROW_UNLESS(limits.max_linear_m_s > 0 && limits.max_angular_rad_s > 0, "command limits must be > 0");
  Impl& m = *impl_;
  m.limits = limits;
  m.watchdog_s = watchdog_s;
  m.reader = CreateListeningReader(p, &geometry_msgs_msg_dds__Twist__desc, topic, &m, &Impl::OnDataAvailable, &m.topic,
                                   &m.listener);
}

DdsCommandSource::~DdsCommandSource() {
  dds_delete(impl_->reader);  // waits for a running listener call to end
  dds_delete_listener(impl_->listener);
}

LatchedCommand DdsCommandSource::Latch(double now_s) {
  Impl& m = *impl_;
  Impl::Valid v;
  LatchedCommand c;
  if (!m.newest.TryGet(&v)) v = m.newest.Get();  // the listener holds it only for a copy
  c.age_s = v.arrival_s < 0 ? -1 : now_s - v.arrival_s;
  c.fresh = v.arrival_s >= 0 && c.age_s <= m.watchdog_s;
  if (c.fresh) {
    c.v = v.v;
    c.w = v.w;
  }
  if (m.was_fresh && !c.fresh) ++m.watchdog_stops;
  m.was_fresh = c.fresh;
  return c;
}

CommandSourceStats DdsCommandSource::stats() const {
  return {impl_->received.load(), impl_->rejected.load(), impl_->watchdog_stops};
}

ValidationReport DdsCommandSource::validation() const {
  std::lock_guard<std::mutex> lock(impl_->reason_mutex);
  return impl_->validator ? impl_->validator->Report() : ValidationReport{};
}

std::string DdsCommandSource::last_rejection() const {
  std::lock_guard<std::mutex> lock(impl_->reason_mutex);
  return impl_->reason;
}

double CommandClockSeconds() { return SteadySeconds(); }

// ---- stamped commands (lockstep) ---------------------------------------------

struct DdsStampedCommandReader::Impl {
  dds_entity_t topic = 0, reader = 0;
  dds_listener_t* listener = nullptr;
  size_t capacity = 1024;
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<StampedTwist> queue;  // guarded by mutex
  std::atomic<uint64_t> received{0}, dropped{0};

  // On Cyclone's listener thread (rd: the reader, which the member may not
  // hold yet)
  void OnData(dds_entity_t rd) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_take(rd, samples, infos, 16, 16);
      if (n <= 0) break;
      const double now = SteadySeconds();
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (int k = 0; k < n; ++k) {
          if (!infos[k].valid_data) continue;
          ++received;
          const auto* t = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(samples[k]);
          if (queue.size() >= capacity) {
            ++dropped;
            continue;
          }
          const auto& v = t->twist;
          queue.push_back({t->header.stamp.sec, t->header.stamp.nanosec,
                           {v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z}, now});
        }
      }
      dds_return_loan(rd, samples, n);
      arrived.notify_one();
    }
  }
  static void OnDataAvailable(dds_entity_t rd, void* arg) { static_cast<Impl*>(arg)->OnData(rd); }
};

DdsStampedCommandReader::DdsStampedCommandReader(DdsParticipant& p, const std::string& topic, size_t capacity)
    : impl_(std::make_unique<Impl>()) {
  SELENE_THROW_UNLESS(capacity > 0, "stamped command queue on '{}': a capacity of 0", topic);
  Impl& m = *impl_;
  m.capacity = capacity;
  m.reader = CreateListeningReader(p, &geometry_msgs_msg_dds__TwistStamped__desc, topic, &m, &Impl::OnDataAvailable,
                                   &m.topic, &m.listener);
}

DdsStampedCommandReader::~DdsStampedCommandReader() {
  dds_delete(impl_->reader);  // waits for a running listener call to end
  dds_delete_listener(impl_->listener);
}

bool DdsStampedCommandReader::Next(double timeout_s, StampedTwist* out) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  if (!m.arrived.wait_for(lock, std::chrono::duration<double>(std::max(0.0, timeout_s)),
                          [&m] { return !m.queue.empty(); }))
    return false;
  *out = m.queue.front();
  m.queue.pop_front();
  return true;
}

uint32_t DdsStampedCommandReader::writers() const {
  dds_subscription_matched_status_t st;
  return dds_get_subscription_matched_status(impl_->reader, &st) == DDS_RETCODE_OK ? st.current_count : 0;
}

uint64_t DdsStampedCommandReader::received() const { return impl_->received.load(); }
uint64_t DdsStampedCommandReader::dropped() const { return impl_->dropped.load(); }

}  // namespace selene::io
