// The console's standard topics again as ROS 2 messages, for Foxglove's and
// Lichtblick's ROS 2 readers and for tools that decode CDR: each of /tf,
// /pose, /pose/predicted, /scene, /camera/delayed and /camera/predicted has
// a twin /ros2/<topic> with message encoding "cdr" (plain CDR, little
// endian, as rmw puts on the wire) and schema encoding "ros2msg": the
// foxglove_msgs types (FrameTransforms, PoseInFrame, SceneUpdate,
// CompressedImage; github.com/foxglove/foxglove-sdk, schemas/ros2) with
// geometry_msgs' Vector3, Point, Quaternion and Pose, their definitions
// given as ROS 2 .msg text, dependencies after the root as
// "MSG: package/Type" sections. Same frames and timestamps as the JSON
// twins (console_messages.h); a client picks either.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "selene/hmi/console_messages.h"
#include "selene/hmi/foxglove_server.h"

namespace selene::hmi {

// "/tf" -> "/ros2/tf"
std::string Ros2Topic(std::string_view json_topic);

// The six CDR channels, in the order of the JSON topics above.
std::vector<ChannelSpec> Ros2ConsoleChannels();

// The ros2msg definition of a root type ("foxglove_msgs/msg/SceneUpdate")
// with every type it uses. Throws selene::Error for a type not served.
std::string Ros2MessageDefinition(const std::string& schema_name);

std::string FrameTransformsCdr(const std::vector<FrameTransformMessage>& transforms);
std::string PoseInFrameCdr(uint64_t t_ns, const std::string& frame_id, double x, double y, double z,
                           const Quaternion& q);
std::string SceneUpdateCdr(uint64_t t_ns, const std::vector<SceneEntityMessage>& entities);
std::string CompressedImageCdr(uint64_t t_ns, const std::string& frame_id, const std::string& format,
                               std::string_view bytes);

}  // namespace selene::hmi
