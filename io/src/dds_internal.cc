#include "dds_internal.h"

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

namespace selene::io::dds_internal {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string DdsError(dds_return_t rc) { return dds_strretcode(rc); }

// ROS 2's default QoS for topics: reliable, keep-last 10, volatile.
dds_qos_t* RosQos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

dds_entity_t MakeTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const std::string& name) {
  const dds_entity_t t = dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr);
  SELENE_THROW_UNLESS(t > 0, "DDS topic '{}' ({}): {}", name, desc->m_typename, DdsError(t));
  return t;
}

void Stamp(builtin_interfaces_msg_dds__Time_* t, double seconds) {
  const double s = std::floor(seconds);
  t->sec = static_cast<int32_t>(s);
  t->nanosec = static_cast<uint32_t>(std::lround((seconds - s) * 1e9) % 1000000000L);
}

// yaw-pitch-roll (z-y-x) to a quaternion
void Quaternion(double yaw, double pitch, double roll, geometry_msgs_msg_dds__Quaternion_* q) {
  const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw), cp = std::cos(0.5 * pitch),
               sp = std::sin(0.5 * pitch), cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
  q->w = cr * cp * cy + sr * sp * sy;
  q->x = sr * cp * cy - cr * sp * sy;
  q->y = cr * sp * cy + sr * cp * sy;
  q->z = cr * cp * sy - sr * sp * cy;
}

// rotation about a unit axis (x, y, z) by angle, as a quaternion x, y, z, w
void AxisAngle(double x, double y, double z, double angle, double q[4]) {
  const double h = 0.5 * angle, sh = std::sin(h);
  q[0] = x * sh;
  q[1] = y * sh;
  q[2] = z * sh;
  q[3] = std::cos(h);
}

// a * b (apply b, then a), quaternions x, y, z, w
void Multiply(const double a[4], const double b[4], double out[4]) {
  const double x = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
  const double y = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
  const double z = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
  const double w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
  out[0] = x;
  out[1] = y;
  out[2] = z;
  out[3] = w;
}

// A TransformStamped pointing into strings that outlive the write.
geometry_msgs_msg_dds__TransformStamped_ ToTransformStamped(const FrameTransform& f, double stamp_s) {
  geometry_msgs_msg_dds__TransformStamped_ t{};
  Stamp(&t.header.stamp, stamp_s);
  t.header.frame_id = const_cast<char*>(f.parent.c_str());
  t.child_frame_id = const_cast<char*>(f.child.c_str());
  t.transform.translation = {f.translation[0], f.translation[1], f.translation[2]};
  t.transform.rotation = {f.rotation[0], f.rotation[1], f.rotation[2], f.rotation[3]};
  return t;
}

// ROS 2's QoS presets for the global topics (rclcpp's ClockQoS, tf2_ros'
// DynamicBroadcasterQoS and StaticBroadcasterQoS).
dds_qos_t* ClockQos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}
dds_qos_t* TfQos() {
  dds_qos_t* q = RosQos();
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
  return q;
}
dds_qos_t* LatchedQos() {
  dds_qos_t* q = RosQos();  // reliable
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

// Iron's and Jazzy's ParticipantEntitiesInfo (16-byte Gids) under the ROS 2
// type name: the same descriptor with its name changed and without the
// XTypes information of its own module name (rmw_cyclonedds and Fast DDS
// match ROS 2 types by name).
const dds_topic_descriptor_t* JazzyGraphDescriptor() {
  static const dds_topic_descriptor_t d = {
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_size,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_align,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_nkeys,
      rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc.m_typename,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_keys,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_nops,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_ops,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_meta,
      {nullptr, 0},
      {nullptr, 0},
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.restrict_data_representation,
  };
  return &d;
}

dds_entity_t CreateListeningReader(DdsParticipant& p, const dds_topic_descriptor_t* desc, const std::string& name,
                                   void* arg, void (*on_data)(dds_entity_t, void*), dds_entity_t* topic,
                                   dds_listener_t** listener) {
  *topic = MakeTopic(p.handle(), desc, name);
  *listener = dds_create_listener(arg);
  dds_lset_data_available(*listener, on_data);
  dds_qos_t* q = RosQos();
  const dds_entity_t reader = dds_create_reader(p.handle(), *topic, q, *listener);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(reader > 0, "DDS reader on '{}': {}", name, DdsError(reader));
  p.AddToNode(reader, /*is_reader=*/true);
  return reader;
}

}  // namespace selene::io::dds_internal
