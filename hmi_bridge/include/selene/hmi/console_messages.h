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

// The channels of `selene drive`, in this order: /camera/delayed, /tf,
// /pose, /pose/predicted, /scene, /camera/predicted, /odom, /odom/predicted,
// /power, /los, /link, /validation, /map (JSON), then the ROS 2 (CDR) twins of
// the first six (console_ros2.h).
std::vector<ChannelSpec> ConsoleChannels();

std::string CompressedImageJson(uint64_t t_ns, const std::string& frame_id, const std::string& format,
                                std::string_view bytes);

struct OdometryMessage {
  uint64_t t_ns = 0;
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0, roll = 0;
  double v = 0, w = 0;
};
std::string OdometryJson(const OdometryMessage& m);

// Foxglove's standard schemas (foxglove.FrameTransforms, PoseInFrame,
// SceneUpdate) as JSON, so that Foxglove's or Lichtblick's 3D panel places
// the rover, its cameras, the terrain and the predicted path. Frames: odom
// (the terrain frame: x east, y north, z up, REP-105), base_link (the
// rover's last known pose), base_link_predicted (where it will be when the
// command now sent arrives), and the cameras' optical frames below them.
struct Quaternion {
  double x = 0, y = 0, z = 0, w = 1;
};
// The rotation of a body with yaw about z, then pitch about y, then roll
// about x (aerospace Z-Y-X; pitch + nose down, as the rover's state).
Quaternion QuaternionFromYawPitchRoll(double yaw, double pitch, double roll);

struct FrameTransformMessage {
  uint64_t t_ns = 0;
  std::string parent, child;
  double x = 0, y = 0, z = 0;
  Quaternion rotation;
};
std::string FrameTransformsJson(const std::vector<FrameTransformMessage>& transforms);
std::string PoseInFrameJson(uint64_t t_ns, const std::string& frame_id, double x, double y, double z,
                            const Quaternion& q);

struct SceneColor {
  double r = 1, g = 1, b = 1, a = 1;
};
struct ScenePoint {
  double x = 0, y = 0, z = 0;
};
// One entity of a SceneUpdate, in frame_id: cubes (centre, yaw, size),
// line strips and triangle lists, each in one colour.
struct SceneEntityMessage {
  std::string id;
  std::string frame_id = "odom";
  double lifetime_s = 0;  // 0: until replaced
  struct Cube {
    ScenePoint centre;
    double yaw = 0, size_x = 1, size_y = 1, size_z = 1;
    SceneColor color;
  };
  struct Line {
    std::vector<ScenePoint> points;
    double thickness_m = 0.1;
    SceneColor color;
  };
  struct Triangles {
    std::vector<ScenePoint> points;  // three per triangle
    SceneColor color;
  };
  std::vector<Cube> cubes;
  std::vector<Line> lines;
  std::vector<Triangles> triangles;
};
std::string SceneUpdateJson(uint64_t t_ns, const std::vector<SceneEntityMessage>& entities);

// {"linear":{"x":..},"angular":{"z":..}} (other fields ignored). Throws
// selene::Error naming what is missing or not a finite number.
void ParseTwistJson(const std::string& payload, double* v, double* w);

}  // namespace selene::hmi
