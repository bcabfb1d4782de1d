#include "selene/hmi/console_messages.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "selene/hmi/console_ros2.h"
#include "selene/runtime/check.h"

namespace selene::hmi {

std::string Base64Encode(std::string_view in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t k = 0;
  for (; k + 2 < in.size(); k += 3) {
    const uint32_t v = static_cast<uint8_t>(in[k]) << 16 | static_cast<uint8_t>(in[k + 1]) << 8 | static_cast<uint8_t>(in[k + 2]);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], kAlphabet[v & 63]};
  }
  if (k + 1 == in.size()) {
    const uint32_t v = static_cast<uint8_t>(in[k]) << 16;
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (k + 2 == in.size()) {
    const uint32_t v = static_cast<uint8_t>(in[k]) << 16 | static_cast<uint8_t>(in[k + 1]) << 8;
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

namespace {

nlohmann::json Vec3Schema() {
  return {{"type", "object"},
          {"properties", {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}}}};
}

nlohmann::json TimeSchema() {
  return {{"type", "object"}, {"properties", {{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}}};
}

nlohmann::json Stamp(uint64_t t_ns) { return {{"sec", t_ns / 1000000000ULL}, {"nsec", t_ns % 1000000000ULL}}; }

std::string Schema(nlohmann::json properties) {
  return nlohmann::json{{"type", "object"}, {"properties", std::move(properties)}}.dump();
}

}  // namespace

std::vector<ChannelSpec> ConsoleChannels() {
  const std::string image = Schema({{"timestamp", TimeSchema()},
                                    {"frame_id", {{"type", "string"}}},
                                    {"data", {{"type", "string"}, {"contentEncoding", "base64"}}},
                                    {"format", {{"type", "string"}}}});
  const std::string odom = Schema(
      {{"timestamp", TimeSchema()},
       {"pose", {{"type", "object"},
                 {"properties", {{"position", Vec3Schema()}, {"yaw", {{"type", "number"}}}, {"pitch", {{"type", "number"}}},
                                 {"roll", {{"type", "number"}}}}}}},
       {"twist", {{"type", "object"}, {"properties", {{"linear", Vec3Schema()}, {"angular", Vec3Schema()}}}}}});
  const std::string power = Schema({{"timestamp", TimeSchema()},
                                    {"state_of_charge", {{"type", "number"}}},
                                    {"energy_Wh", {{"type", "number"}}}});
  const std::string los = Schema({{"timestamp", TimeSchema()},
                                  {"visible_terrain_ray", {{"type", "boolean"}}}});
  const std::string link = Schema({{"timestamp", TimeSchema()},
                                   {"uplink_delay_s", {{"type", "number"}}},
                                   {"downlink_delay_s", {{"type", "number"}}},
                                   {"telemetry_age_s", {{"type", "number"}}},
                                   {"commands_in_flight", {{"type", "integer"}}},
                                   {"images_dropped", {{"type", "integer"}}}});
  // the plan view: a shaded-relief image of the operator's terrain (north
  // up) and where its pixels lie in the terrain frame
  const std::string map = Schema({{"timestamp", TimeSchema()},
                                  {"format", {{"type", "string"}}},
                                  {"data", {{"type", "string"}, {"contentEncoding", "base64"}}},
                                  {"origin_x_m", {{"type", "number"}}},
                                  {"origin_y_m", {{"type", "number"}}},
                                  {"spacing_m", {{"type", "number"}}},
                                  {"width", {{"type", "integer"}}},
                                  {"height", {{"type", "integer"}}},
                                  {"base", Vec3Schema()}});
  const std::string validation = Schema({{"timestamp", TimeSchema()},
                                         {"rule", {{"type", "string"}}},
                                         {"detail", {{"type", "string"}}},
                                         {"total", {{"type", "integer"}}}});
  // Foxglove's standard schemas, described by the fields Selene fills (the
  // full definitions are Foxglove's; tests validate every message against them)
  const nlohmann::json quat = {{"type", "object"},
                               {"properties",
                                {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}},
                                 {"w", {{"type", "number"}}}}}};
  const nlohmann::json pose = {{"type", "object"}, {"properties", {{"position", Vec3Schema()}, {"orientation", quat}}}};
  const std::string transforms = Schema(
      {{"transforms",
        {{"type", "array"},
         {"items",
          {{"type", "object"},
           {"properties",
            {{"timestamp", TimeSchema()}, {"parent_frame_id", {{"type", "string"}}}, {"child_frame_id", {{"type", "string"}}},
             {"translation", Vec3Schema()}, {"rotation", quat}}}}}}}});
  const std::string pose_in_frame = Schema({{"timestamp", TimeSchema()}, {"frame_id", {{"type", "string"}}}, {"pose", pose}});
  const std::string scene = Schema({{"deletions", {{"type", "array"}}},
                                    {"entities", {{"type", "array"}, {"items", {{"type", "object"}}}}}});
  std::vector<ChannelSpec> out = {{"/camera/delayed", "foxglove.CompressedImage", image},
          {"/tf", "foxglove.FrameTransforms", transforms},
          {"/pose", "foxglove.PoseInFrame", pose_in_frame},
          {"/pose/predicted", "foxglove.PoseInFrame", pose_in_frame},
          {"/scene", "foxglove.SceneUpdate", scene},
          {"/camera/predicted", "foxglove.CompressedImage", image},
          {"/odom", "selene.Odometry", odom},
          {"/odom/predicted", "selene.Odometry", odom},
          {"/power", "selene.Power", power},
          {"/los", "selene.LineOfSight", los},
          {"/link", "selene.LinkStatus", link},
          {"/validation", "selene.ValidationEvent", validation},
          {"/map", "selene.PlanView", map}};
  for (ChannelSpec& c : Ros2ConsoleChannels()) out.push_back(std::move(c));
  return out;
}

Quaternion QuaternionFromYawPitchRoll(double yaw, double pitch, double roll) {
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2), cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}

namespace {

nlohmann::json Vec(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
nlohmann::json Quat(const Quaternion& q) { return {{"x", q.x}, {"y", q.y}, {"z", q.z}, {"w", q.w}}; }
nlohmann::json Color(const SceneColor& c) { return {{"r", c.r}, {"g", c.g}, {"b", c.b}, {"a", c.a}}; }
nlohmann::json Pose(double x, double y, double z, const Quaternion& q) {
  return {{"position", Vec(x, y, z)}, {"orientation", Quat(q)}};
}
nlohmann::json Points(const std::vector<ScenePoint>& pts) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : pts) a.push_back(Vec(p.x, p.y, p.z));
  return a;
}

}  // namespace

std::string FrameTransformsJson(const std::vector<FrameTransformMessage>& transforms) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& t : transforms)
    list.push_back({{"timestamp", Stamp(t.t_ns)},
                    {"parent_frame_id", t.parent},
                    {"child_frame_id", t.child},
                    {"translation", Vec(t.x, t.y, t.z)},
                    {"rotation", Quat(t.rotation)}});
  return nlohmann::json{{"transforms", list}}.dump();
}

std::string PoseInFrameJson(uint64_t t_ns, const std::string& frame_id, double x, double y, double z,
                            const Quaternion& q) {
  return nlohmann::json{{"timestamp", Stamp(t_ns)}, {"frame_id", frame_id}, {"pose", Pose(x, y, z, q)}}.dump();
}

std::string SceneUpdateJson(uint64_t t_ns, const std::vector<SceneEntityMessage>& entities) {
  const Quaternion identity;
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : entities) {
    nlohmann::json cubes = nlohmann::json::array(), lines = nlohmann::json::array(),
                   triangles = nlohmann::json::array();
    for (const auto& c : e.cubes)
      cubes.push_back({{"pose", Pose(c.centre.x, c.centre.y, c.centre.z, QuaternionFromYawPitchRoll(c.yaw, 0, 0))},
                       {"size", Vec(c.size_x, c.size_y, c.size_z)},
                       {"color", Color(c.color)}});
    for (const auto& l : e.lines)
      lines.push_back({{"type", 0},  // LINE_STRIP
                       {"pose", Pose(0, 0, 0, identity)},
                       {"thickness", l.thickness_m},
                       {"scale_invariant", false},
                       {"points", Points(l.points)},
                       {"color", Color(l.color)},
                       {"colors", nlohmann::json::array()},
                       {"indices", nlohmann::json::array()}});
    for (const auto& t : e.triangles)
      triangles.push_back({{"pose", Pose(0, 0, 0, identity)},
                           {"points", Points(t.points)},
                           {"color", Color(t.color)},
                           {"colors", nlohmann::json::array()},
                           {"indices", nlohmann::json::array()}});
    const uint64_t life_ns = static_cast<uint64_t>(std::llround(std::max(0.0, e.lifetime_s) * 1e9));
    list.push_back({{"timestamp", Stamp(t_ns)},
                    {"frame_id", e.frame_id},
                    {"id", e.id},
                    {"lifetime", Stamp(life_ns)},
                    {"frame_locked", false},
                    {"metadata", nlohmann::json::array()},
                    {"arrows", nlohmann::json::array()},
                    {"cubes", cubes},
                    {"spheres", nlohmann::json::array()},
                    {"cylinders", nlohmann::json::array()},
                    {"lines", lines},
                    {"triangles", triangles},
                    {"texts", nlohmann::json::array()},
                    {"models", nlohmann::json::array()}});
  }
  return nlohmann::json{{"deletions", nlohmann::json::array()}, {"entities", list}}.dump();
}

std::string CompressedImageJson(uint64_t t_ns, const std::string& frame_id, const std::string& format,
                                std::string_view bytes) {
  return nlohmann::json{{"timestamp", Stamp(t_ns)}, {"frame_id", frame_id}, {"format", format},
                        {"data", Base64Encode(bytes)}}
      .dump();
}

std::string OdometryJson(const OdometryMessage& m) {
  return nlohmann::json{{"timestamp", Stamp(m.t_ns)},
                        {"pose", {{"position", {{"x", m.x}, {"y", m.y}, {"z", m.z}}}, {"yaw", m.yaw},
                                  {"pitch", m.pitch}, {"roll", m.roll}}},
                        {"twist", {{"linear", {{"x", m.v}, {"y", 0.0}, {"z", 0.0}}},
                                   {"angular", {{"x", 0.0}, {"y", 0.0}, {"z", m.w}}}}}}
      .dump();
}

void ParseTwistJson(const std::string& payload, double* v, double* w) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(payload);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("Twist: malformed JSON: ") + e.what());
  }
  auto number = [&](const char* a, const char* b) {
    SELENE_THROW_UNLESS(j.is_object() && j.contains(a) && j[a].is_object() && j[a].contains(b) && j[a][b].is_number(),
                        "Twist: {}.{} missing or not a number", a, b);
    const double x = j[a][b].get<double>();
    SELENE_THROW_UNLESS(std::isfinite(x), "Twist: {}.{} is not finite", a, b);
    return x;
  };
  *v = number("linear", "x");
  *w = number("angular", "z");
}

}  // namespace selene::hmi
