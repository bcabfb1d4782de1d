// The console's channels and their JSON messages (encoding "json", JSON
// Schema): camera images as foxglove.CompressedImage (base64 data, as
// Foxglove's JSON encoding has it), odometry, power, line of sight, link
// status and validation events as Selene's own schemas; and the drive
// command clients publish, geometry_msgs/msg/Twist in JSON.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "selene/hmi/foxglove_server.h"

namespace selene::hmi {

std::string Base64Encode(std::string_view bytes);

// The channels of `selene drive`, in this order: /camera/delayed,
// /camera/predicted, /odom, /odom/predicted, /power, /los, /link, /validation,
// /map.
std::vector<ChannelSpec> ConsoleChannels();

std::string CompressedImageJson(uint64_t t_ns, const std::string& frame_id, const std::string& format,
                                std::string_view bytes);

struct OdometryMessage {
  uint64_t t_ns = 0;
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0, roll = 0;
  double v = 0, w = 0;
};
std::string OdometryJson(const OdometryMessage& m);

// {"linear":{"x":..},"angular":{"z":..}} (other fields ignored). Throws
// selene::Error naming what is missing or not a finite number.
void ParseTwistJson(const std::string& payload, double* v, double* w);

}  // namespace selene::hmi
