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

// Telemetry out: the sink (odometry, IMU, joints, battery, link status,
// /clock, /tf, /tf_static) and the camera sink.
namespace selene::io {

using namespace dds_internal;

// ---- telemetry sink --------------------------------------------------------

struct DdsTelemetrySink::Impl {
  explicit Impl(size_t capacity) : queue(capacity) {}
  SpscQueue<TelemetrySample> queue;
  bool on_caller = false;  // Delivery::kCaller: no thread, no queue
  dds_entity_t participant = 0;
  std::atomic<uint64_t> queued{0}, published{0}, dropped{0}, clocks{0};
  std::atomic<bool> stop{false};
  std::atomic<int64_t> clock_ns{-1};  // the loop's newest time (-1: none yet)
  int64_t clock_published_ns = -1;    // publisher thread only
  dds_entity_t odom = 0, imu = 0, joints = 0, battery = 0, link = 0, clock = 0, tf = 0, tf_static = 0;
  RosFrames frames;
  // the frame names of /tf, made once (the messages point into them)
  std::array<FrameTransform, 13> moving;
  std::string odom_frame = "odom", base_frame = "base_link", imu_frame = "imu_link";
  std::thread thread;

  void PublishTf(const TelemetrySample& s) {
    geometry_msgs_msg_dds__TransformStamped_ t[13];
    FrameTransform& base = moving[0];
    base.translation[0] = s.x;
    base.translation[1] = s.y;
    base.translation[2] = s.z;
    geometry_msgs_msg_dds__Quaternion_ q;
    Quaternion(s.yaw, s.pitch, s.roll, &q);
    base.rotation[0] = q.x;
    base.rotation[1] = q.y;
    base.rotation[2] = q.z;
    base.rotation[3] = q.w;
    uint32_t n = 1;
    if (frames.wheels) {
      for (int k = 0; k < 6; ++k) {
        AxisAngle(0, 0, 1, s.steer[k], moving[1 + 2 * k].rotation);
        AxisAngle(0, 1, 0, s.wheel_angle[k], moving[2 + 2 * k].rotation);
      }
      n = 13;
    }
    for (uint32_t k = 0; k < n; ++k) t[k] = ToTransformStamped(moving[k], s.stamp_s);
    tf2_msgs_msg_dds__TFMessage_ m{};
    m.transforms = {n, n, t, false};
    dds_write(tf, &m);
  }

  void Publish(const TelemetrySample& s) {
    const auto on = [&s](TelemetryTopic t) { return (s.topics >> t) & 1u; };
    if (on(kOdom)) PublishTf(s);
    if (on(kOdom)) {
      nav_msgs_msg_dds__Odometry_ o{};
      Stamp(&o.header.stamp, s.stamp_s);
      o.header.frame_id = odom_frame.data();
      o.child_frame_id = base_frame.data();
      o.pose.pose.position = {s.x, s.y, s.z};
      Quaternion(s.yaw, s.pitch, s.roll, &o.pose.pose.orientation);
      // ROS: the twist is in the child (body) frame
      const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
      o.twist.twist.linear = {c * s.vx + sn * s.vy, -sn * s.vx + c * s.vy, s.vz};
      o.twist.twist.angular = {s.wx, s.wy, s.wz};
      dds_write(odom, &o);
    }
    if (on(kImu)) {
      sensor_msgs_msg_dds__Imu_ m{};
      Stamp(&m.header.stamp, s.stamp_s);
      m.header.frame_id = imu_frame.data();
      Quaternion(s.yaw, s.pitch, s.roll, &m.orientation);
      m.angular_velocity = {s.gyro[0], s.gyro[1], s.gyro[2]};
      m.linear_acceleration = {s.accel[0], s.accel[1], s.accel[2]};
      dds_write(imu, &m);
    }
    if (on(kJointStates)) {
      static char* kNames[18] = {
          const_cast<char*>("steer_fl"), const_cast<char*>("steer_fr"), const_cast<char*>("steer_ml"),
          const_cast<char*>("steer_mr"), const_cast<char*>("steer_rl"), const_cast<char*>("steer_rr"),
          const_cast<char*>("wheel_fl"), const_cast<char*>("wheel_fr"), const_cast<char*>("wheel_ml"),
          const_cast<char*>("wheel_mr"), const_cast<char*>("wheel_rl"), const_cast<char*>("wheel_rr")};
      double pos[12], vel[12];
      for (int k = 0; k < 6; ++k) {
        pos[k] = s.steer[k];
        vel[k] = 0;
        pos[6 + k] = s.wheel_angle[k];
        vel[6 + k] = s.wheel_speed[k];
      }
      sensor_msgs_msg_dds__JointState_ j{};
      Stamp(&j.header.stamp, s.stamp_s);
      j.header.frame_id = const_cast<char*>("");
      j.name = {12, 12, kNames, false};
      j.position = {12, 12, pos, false};
      j.velocity = {12, 12, vel, false};
      dds_write(joints, &j);
    }
    if (s.battery && on(kBattery)) {
      sensor_msgs_msg_dds__BatteryState_ b{};
      Stamp(&b.header.stamp, s.stamp_s);
      b.header.frame_id = const_cast<char*>("");
      b.voltage = static_cast<float>(s.battery_voltage);
      b.current = static_cast<float>(s.battery_current);
      b.percentage = static_cast<float>(s.battery_soc);
      b.temperature = b.charge = b.capacity = b.design_capacity = std::nanf("");
      b.present = true;
      b.location = const_cast<char*>("");
      b.serial_number = const_cast<char*>("");
      dds_write(battery, &b);
    }
    if (on(kLinkStatus)) {
      selene_msgs_msg_dds__LinkStatus_ l{};
      Stamp(&l.header.stamp, s.stamp_s);
      l.header.frame_id = const_cast<char*>("");
      l.command_fresh = s.command_fresh;
      l.command_age_s = s.command_age_s;
      l.commands_received = s.commands_received;
      l.commands_rejected = s.commands_rejected;
      l.telemetry_dropped = dropped.load();
      dds_write(link, &l);
    }
    ++published;
  }

  // The newest simulated time, once: true when there was one to write.
  bool PublishClock() {
    const int64_t ns = clock_ns.load(std::memory_order_acquire);
    if (ns < 0 || ns == clock_published_ns) return false;
    clock_published_ns = ns;
    rosgraph_msgs_msg_dds__Clock_ c{};
    c.clock.sec = static_cast<int32_t>(ns / 1000000000);
    c.clock.nanosec = static_cast<uint32_t>(ns % 1000000000);
    dds_write(clock, &c);
    ++clocks;
    return true;
  }

  void Run() {
    TelemetrySample s;
    while (!stop.load(std::memory_order_acquire)) {
      bool any = PublishClock();
      while (queue.TryPop(&s)) {
        PublishClock();  // time first: a use_sim_time node sees the time of what follows
        Publish(s);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    PublishClock();
    while (queue.TryPop(&s)) Publish(s);
  }
};

DdsTelemetrySink::DdsTelemetrySink(DdsParticipant& p, size_t capacity, const RosFrames& frames, Delivery delivery)
    : impl_(std::make_unique<Impl>(delivery == Delivery::kCaller ? 1 : capacity)) {
  Impl& m = *impl_;
  m.on_caller = delivery == Delivery::kCaller;
  m.participant = p.handle();
  const std::string& ns = p.config().ns;
  dds_qos_t* q = RosQos();
  const auto writer = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic(ns, name)), q, nullptr);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic(ns, name), DdsError(w));
    return w;
  };
  m.odom = writer(&nav_msgs_msg_dds__Odometry__desc, "odom");
  m.imu = writer(&sensor_msgs_msg_dds__Imu__desc, "imu");
  m.joints = writer(&sensor_msgs_msg_dds__JointState__desc, "joint_states");
  m.battery = writer(&sensor_msgs_msg_dds__BatteryState__desc, "battery_state");
  m.link = writer(&selene_msgs_msg_dds__LinkStatus__desc, "selene/link_status");
  dds_delete_qos(q);
  // the global topics: no namespace, as tf2 and rclcpp name them
  const auto global = [&](const dds_topic_descriptor_t* desc, const std::string& name, dds_qos_t* qos) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic("", name)), qos, nullptr);
    dds_delete_qos(qos);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic("", name), DdsError(w));
    return w;
  };
  m.clock = global(&rosgraph_msgs_msg_dds__Clock__desc, "clock", ClockQos());
  m.tf = global(&tf2_msgs_msg_dds__TFMessage__desc, "tf", TfQos());
  m.tf_static = global(&tf2_msgs_msg_dds__TFMessage__desc, "tf_static", LatchedQos());
  for (const dds_entity_t w : {m.odom, m.imu, m.joints, m.battery, m.link, m.clock, m.tf, m.tf_static})
    p.AddToNode(w, /*is_reader=*/false);
  m.frames = frames;
  const std::string& pre = frames.frame_prefix;
  m.odom_frame = pre + "odom";
  m.base_frame = pre + "base_link";
  m.imu_frame = pre + "imu_link";
  m.moving[0] = {m.odom_frame, m.base_frame};
  for (int k = 0; k < 6; ++k) {
    const std::string steer = fmt::format("{}steer_{}_link", pre, kWheelNames[k]);
    m.moving[1 + 2 * k] = {m.base_frame, steer};
    for (int i = 0; i < 3; ++i) m.moving[1 + 2 * k].translation[i] = frames.hub[k][i];
    m.moving[2 + 2 * k] = {steer, fmt::format("{}wheel_{}_link", pre, kWheelNames[k])};
  }
  // /tf_static once, stamped at the start of the run: transient local keeps
  // it for every subscriber that comes later
  const std::vector<FrameTransform> fixed = StaticTransforms(frames);
  std::vector<geometry_msgs_msg_dds__TransformStamped_> st;
  for (const FrameTransform& f : fixed) st.push_back(ToTransformStamped(f, 0.0));
  tf2_msgs_msg_dds__TFMessage_ sm{};
  sm.transforms = {static_cast<uint32_t>(st.size()), static_cast<uint32_t>(st.size()), st.data(), false};
  const dds_return_t rc = dds_write(m.tf_static, &sm);
  SELENE_THROW_UNLESS(rc == DDS_RETCODE_OK, "DDS write on 'rt/tf_static': {}", DdsError(rc));
  if (!m.on_caller) m.thread = std::thread([&m] { m.Run(); });
}

DdsTelemetrySink::~DdsTelemetrySink() {
  impl_->stop.store(true, std::memory_order_release);
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool DdsTelemetrySink::Push(const TelemetrySample& s) {
  if (impl_->on_caller) {
    ++impl_->queued;
    impl_->Publish(s);
    return true;
  }
  if (!impl_->queue.TryPush(s)) {
    ++impl_->dropped;
    return false;
  }
  ++impl_->queued;
  return true;
}

TelemetryStats DdsTelemetrySink::stats() const {
  return {impl_->queued.load(), impl_->published.load(), impl_->dropped.load(), impl_->clocks.load()};
}

void DdsTelemetrySink::SetClock(double stamp_s) {
  impl_->clock_ns.store(std::llround(stamp_s * 1e9), std::memory_order_release);
  if (impl_->on_caller) impl_->PublishClock();
}

uint32_t DdsTelemetrySink::remote_odometry_readers() const {
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_subscriptions(impl_->odom, handles, 64);
  if (n <= 0) return 0;
  dds_guid_t own;
  if (dds_get_guid(impl_->participant, &own) != DDS_RETCODE_OK) return 0;
  uint32_t remote = 0;
  for (int k = 0; k < std::min<int>(n, 64); ++k) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(impl_->odom, handles[k]);
    if (e == nullptr) continue;
    // a GUID's first 12 bytes are its participant's prefix
    if (std::memcmp(e->participant_key.v, own.v, 12) != 0) ++remote;
    dds_builtintopic_free_endpoint(e);
  }
  return remote;
}

// ---- camera ------------------------------------------------------------------

struct DdsCameraSink::Impl {
  struct Image {
    double stamp_s = 0;
    std::string format;
    std::vector<uint8_t> data;
  };
  explicit Impl(size_t capacity) : queue(capacity) {}
  SpscQueue<Image> queue;
  std::atomic<uint64_t> queued{0}, published{0}, dropped{0};
  std::atomic<bool> stop{false};
  CameraModel model;
  std::string frame_id;
  dds_entity_t image = 0, info = 0;
  std::thread thread;

  void Publish(Image& im) {
    sensor_msgs_msg_dds__CompressedImage_ c{};
    Stamp(&c.header.stamp, im.stamp_s);
    c.header.frame_id = frame_id.data();
    c.format = im.format.data();
    c.data = {static_cast<uint32_t>(im.data.size()), static_cast<uint32_t>(im.data.size()), im.data.data(), false};
    dds_write(image, &c);
    // the pinhole: K, no distortion (plumb_bob with zero coefficients), R
    // the identity (a monocular camera), P = [K | 0]
    sensor_msgs_msg_dds__CameraInfo_ ci{};
    ci.header = c.header;
    ci.width = static_cast<uint32_t>(model.width);
    ci.height = static_cast<uint32_t>(model.height);
    ci.distortion_model = const_cast<char*>("plumb_bob");
    double d[5] = {0, 0, 0, 0, 0};
    ci.d = {5, 5, d, false};
    const double k[9] = {model.fx, 0, model.cx, 0, model.fy, model.cy, 0, 0, 1};
    std::copy(k, k + 9, ci.k);
    const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::copy(r, r + 9, ci.r);
    const double pm[12] = {model.fx, 0, model.cx, 0, 0, model.fy, model.cy, 0, 0, 0, 1, 0};
    std::copy(pm, pm + 12, ci.p);
    ci.roi.width = ci.roi.height = 0;  // the whole image
    dds_write(info, &ci);
    ++published;
  }

  void Run() {
    Image im;
    while (!stop.load(std::memory_order_acquire)) {
      bool any = false;
      while (queue.TryPop(&im)) {
        Publish(im);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    while (queue.TryPop(&im)) Publish(im);
  }
};

DdsCameraSink::DdsCameraSink(DdsParticipant& p, const CameraModel& model, size_t capacity)
    : impl_(std::make_unique<Impl>(capacity)) {
  SELENE_THROW_UNLESS(model.width > 0 && model.height > 0 && model.fx > 0 && model.fy > 0,
                      "camera '{}': {}x{} pixels with focal lengths {}, {}: all must be > 0", model.name, model.width,
                      model.height, model.fx, model.fy);
  SELENE_THROW_UNLESS(!model.name.empty() && model.name.front() != '/' && model.name.back() != '/',
                      "camera name '{}': not empty, no slash at either end", model.name);
  Impl& m = *impl_;
  m.model = model;
  m.frame_id = model.name + "_optical_frame";
  const std::string& ns = p.config().ns;
  dds_qos_t* q = RosQos();
  const auto writer = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic(ns, name)), q, nullptr);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic(ns, name), DdsError(w));
    p.AddToNode(w, /*is_reader=*/false);
    return w;
  };
  m.image = writer(&sensor_msgs_msg_dds__CompressedImage__desc, model.name + "/image_raw/compressed");
  m.info = writer(&sensor_msgs_msg_dds__CameraInfo__desc, model.name + "/camera_info");
  dds_delete_qos(q);
  m.thread = std::thread([&m] { m.Run(); });
}

DdsCameraSink::~DdsCameraSink() {
  impl_->stop.store(true, std::memory_order_release);
  impl_->thread.join();
}

bool DdsCameraSink::Push(double stamp_s, const std::string& format, const std::vector<uint8_t>& data) {
  if (!impl_->queue.TryPush({stamp_s, format, data})) {
    ++impl_->dropped;
    return false;
  }
  ++impl_->queued;
  return true;
}

CameraStats DdsCameraSink::stats() const {
  return {impl_->queued.load(), impl_->published.load(), impl_->dropped.load()};
}

}  // namespace selene::io
