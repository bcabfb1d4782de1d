// What io/src/dds_*.cc share: Cyclone error text, the steady clock, ROS 2's
// QoS presets, topics, stamps and quaternions, and the Jazzy graph type.
// Private to io.
#pragma once

#include <dds/dds.h>

#include <string>

#include "ros2.h"
#include "selene/io/dds.h"

namespace selene::io::dds_internal {

double SteadySeconds();
std::string DdsError(dds_return_t rc);
// ROS 2's default QoS for topics: reliable, keep-last 10, volatile.
dds_qos_t* RosQos();
dds_entity_t MakeTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const std::string& name);
void Stamp(builtin_interfaces_msg_dds__Time_* t, double seconds);
// yaw-pitch-roll (z-y-x) to a quaternion
void Quaternion(double yaw, double pitch, double roll, geometry_msgs_msg_dds__Quaternion_* q);
// rotation about a unit axis (x, y, z) by angle, as a quaternion x, y, z, w
void AxisAngle(double x, double y, double z, double angle, double q[4]);
// a * b (apply b, then a), quaternions x, y, z, w
void Multiply(const double a[4], const double b[4], double out[4]);
// A TransformStamped pointing into strings that outlive the write.
geometry_msgs_msg_dds__TransformStamped_ ToTransformStamped(const FrameTransform& f, double stamp_s);
// ROS 2's QoS presets for the global topics (rclcpp's ClockQoS, tf2_ros'
// DynamicBroadcasterQoS and StaticBroadcasterQoS).
dds_qos_t* ClockQos();
dds_qos_t* TfQos();
dds_qos_t* LatchedQos();
// A reader of `name` with ROS 2's default QoS whose data-available callback
// is on_data(reader, arg), added to the participant's node. Fills the topic
// and listener it made (the caller deletes the reader, then the listener).
// Throws selene::Error naming the topic when Cyclone refuses the reader.
dds_entity_t CreateListeningReader(DdsParticipant& p, const dds_topic_descriptor_t* desc, const std::string& name,
                                   void* arg, void (*on_data)(dds_entity_t, void*), dds_entity_t* topic,
                                   dds_listener_t** listener);
// Iron's and Jazzy's ParticipantEntitiesInfo (16-byte Gids) under the ROS 2 type name.
const dds_topic_descriptor_t* JazzyGraphDescriptor();

}  // namespace selene::io::dds_internal
