#include "selene/hmi/console_ros2.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "selene/runtime/cdr.h"
#include "selene/runtime/check.h"

namespace selene::hmi {
namespace {

// Field lists of the types served, as in their .msg files (comments left
// out). Types of other packages are written package/Type, as .msg files do;
// builtin_interfaces' Time and Duration are ROS 2 built-ins and need no
// definition.
const std::map<std::string, std::vector<std::string>>& Definitions() {
  static const std::map<std::string, std::vector<std::string>> defs = {
      {"geometry_msgs/Vector3", {"float64 x", "float64 y", "float64 z"}},
      {"geometry_msgs/Point", {"float64 x", "float64 y", "float64 z"}},
      {"geometry_msgs/Quaternion", {"float64 x", "float64 y", "float64 z", "float64 w"}},
      {"geometry_msgs/Pose", {"geometry_msgs/Point position", "geometry_msgs/Quaternion orientation"}},
      {"foxglove_msgs/Color", {"float64 r", "float64 g", "float64 b", "float64 a"}},
      {"foxglove_msgs/KeyValuePair", {"string key", "string value"}},
      {"foxglove_msgs/FrameTransform",
       {"builtin_interfaces/Time timestamp", "string parent_frame_id", "string child_frame_id",
        "geometry_msgs/Vector3 translation", "geometry_msgs/Quaternion rotation"}},
      {"foxglove_msgs/FrameTransforms", {"foxglove_msgs/FrameTransform[] transforms"}},
      {"foxglove_msgs/PoseInFrame",
       {"builtin_interfaces/Time timestamp", "string frame_id", "geometry_msgs/Pose pose"}},
      {"foxglove_msgs/CompressedImage",
       {"builtin_interfaces/Time timestamp", "string frame_id", "uint8[] data", "string format"}},
      {"foxglove_msgs/SceneEntityDeletion",
       {"builtin_interfaces/Time timestamp", "uint8 MATCHING_ID=0", "uint8 ALL=1", "uint8 type", "string id"}},
      {"foxglove_msgs/ArrowPrimitive",
       {"geometry_msgs/Pose pose", "float64 shaft_length", "float64 shaft_diameter", "float64 head_length",
        "float64 head_diameter", "foxglove_msgs/Color color"}},
      {"foxglove_msgs/CubePrimitive", {"geometry_msgs/Pose pose", "geometry_msgs/Vector3 size", "foxglove_msgs/Color color"}},
      {"foxglove_msgs/SpherePrimitive",
       {"geometry_msgs/Pose pose", "geometry_msgs/Vector3 size", "foxglove_msgs/Color color"}},
      {"foxglove_msgs/CylinderPrimitive",
       {"geometry_msgs/Pose pose", "geometry_msgs/Vector3 size", "float64 bottom_scale", "float64 top_scale",
        "foxglove_msgs/Color color"}},
      {"foxglove_msgs/LinePrimitive",
       {"uint8 LINE_STRIP=0", "uint8 LINE_LOOP=1", "uint8 LINE_LIST=2", "uint8 type", "geometry_msgs/Pose pose",
        "float64 thickness", "bool scale_invariant", "geometry_msgs/Point[] points", "foxglove_msgs/Color color",
        "foxglove_msgs/Color[] colors", "uint32[] indices"}},
      {"foxglove_msgs/TriangleListPrimitive",
       {"geometry_msgs/Pose pose", "geometry_msgs/Point[] points", "foxglove_msgs/Color color",
        "foxglove_msgs/Color[] colors", "uint32[] indices"}},
      {"foxglove_msgs/TextPrimitive",
       {"geometry_msgs/Pose pose", "bool billboard", "float64 font_size", "bool scale_invariant",
        "foxglove_msgs/Color color", "string text"}},
      {"foxglove_msgs/ModelPrimitive",
       {"geometry_msgs/Pose pose", "geometry_msgs/Vector3 scale", "foxglove_msgs/Color color", "bool override_color",
        "string url", "string media_type", "uint8[] data"}},
      {"foxglove_msgs/SceneEntity",
       {"builtin_interfaces/Time timestamp", "string frame_id", "string id", "builtin_interfaces/Duration lifetime",
        "bool frame_locked", "foxglove_msgs/KeyValuePair[] metadata", "foxglove_msgs/ArrowPrimitive[] arrows",
        "foxglove_msgs/CubePrimitive[] cubes", "foxglove_msgs/SpherePrimitive[] spheres",
        "foxglove_msgs/CylinderPrimitive[] cylinders", "foxglove_msgs/LinePrimitive[] lines",
        "foxglove_msgs/TriangleListPrimitive[] triangles", "foxglove_msgs/TextPrimitive[] texts",
        "foxglove_msgs/ModelPrimitive[] models"}},
      {"foxglove_msgs/SceneUpdate",
       {"foxglove_msgs/SceneEntityDeletion[] deletions", "foxglove_msgs/SceneEntity[] entities"}},
  };
  return defs;
}

// "foxglove_msgs/msg/SceneUpdate" -> "foxglove_msgs/SceneUpdate"
std::string MsgName(const std::string& schema_name) {
  const size_t at = schema_name.find("/msg/");
  return at == std::string::npos ? schema_name : schema_name.substr(0, at) + "/" + schema_name.substr(at + 5);
}

// The field's type without its array suffix, when it is a defined type.
std::string FieldType(const std::string& field) {
  std::string type = field.substr(0, field.find(' '));
  if (const size_t b = type.find('['); b != std::string::npos) type.resize(b);
  return type.find('/') != std::string::npos && !type.starts_with("builtin_interfaces/") ? type : std::string();
}

void AddWithDependencies(const std::string& name, bool root, std::set<std::string>* seen, std::string* out) {
  const auto it = Definitions().find(name);
  SELENE_THROW_UNLESS(it != Definitions().end(), "no ROS 2 definition of '{}' is served", name);
  if (!root) *out += std::string(80, '=') + "\nMSG: " + name + "\n";
  for (const std::string& f : it->second) *out += f + "\n";
  for (const std::string& f : it->second) {
    const std::string dep = FieldType(f);
    if (!dep.empty() && seen->insert(dep).second) AddWithDependencies(dep, false, seen, out);
  }
}

void Pose(cdr::CdrWriter& w, double x, double y, double z, const Quaternion& q) {
  for (const double v : {x, y, z, q.x, q.y, q.z, q.w}) w.F64(v);
}
void Vec3(cdr::CdrWriter& w, double x, double y, double z) {
  for (const double v : {x, y, z}) w.F64(v);
}
void Color(cdr::CdrWriter& w, const SceneColor& c) {
  for (const double v : {c.r, c.g, c.b, c.a}) w.F64(v);
}
void Points(cdr::CdrWriter& w, const std::vector<ScenePoint>& pts) {
  w.SequenceLength(pts.size());
  for (const ScenePoint& p : pts) Vec3(w, p.x, p.y, p.z);
}

}  // namespace

std::string Ros2Topic(std::string_view json_topic) {
  std::string t = "/ros2";
  t += json_topic;
  return t;
}

std::string Ros2MessageDefinition(const std::string& schema_name) {
  const std::string root = MsgName(schema_name);
  std::set<std::string> seen{root};
  std::string out;
  AddWithDependencies(root, true, &seen, &out);
  return out;
}

std::vector<ChannelSpec> Ros2ConsoleChannels() {
  const std::pair<const char*, const char*> topics[] = {
      {"/camera/delayed", "foxglove_msgs/msg/CompressedImage"}, {"/tf", "foxglove_msgs/msg/FrameTransforms"},
      {"/pose", "foxglove_msgs/msg/PoseInFrame"},               {"/pose/predicted", "foxglove_msgs/msg/PoseInFrame"},
      {"/scene", "foxglove_msgs/msg/SceneUpdate"},              {"/camera/predicted", "foxglove_msgs/msg/CompressedImage"}};
  std::vector<ChannelSpec> out;
  for (const auto& [topic, type] : topics) out.push_back({Ros2Topic(topic), type, Ros2MessageDefinition(type), "cdr", "ros2msg"});
  return out;
}

std::string FrameTransformsCdr(const std::vector<FrameTransformMessage>& transforms) {
  cdr::CdrWriter w;
  w.SequenceLength(transforms.size());
  for (const FrameTransformMessage& t : transforms) {
    w.Time(t.t_ns);
    w.String(t.parent);
    w.String(t.child);
    Vec3(w, t.x, t.y, t.z);
    for (const double v : {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w}) w.F64(v);
  }
  return w.Take();
}

std::string PoseInFrameCdr(uint64_t t_ns, const std::string& frame_id, double x, double y, double z,
                           const Quaternion& q) {
  cdr::CdrWriter w;
  w.Time(t_ns);
  w.String(frame_id);
  Pose(w, x, y, z, q);
  return w.Take();
}

std::string CompressedImageCdr(uint64_t t_ns, const std::string& frame_id, const std::string& format,
                               std::string_view bytes) {
  cdr::CdrWriter w;
  w.Time(t_ns);
  w.String(frame_id);
  w.Bytes(bytes);
  w.String(format);
  return w.Take();
}

std::string SceneUpdateCdr(uint64_t t_ns, const std::vector<SceneEntityMessage>& entities) {
  const Quaternion identity;
  cdr::CdrWriter w;
  w.SequenceLength(0);  // deletions
  w.SequenceLength(entities.size());
  for (const SceneEntityMessage& e : entities) {
    w.Time(t_ns);
    w.String(e.frame_id);
    w.String(e.id);
    w.Time(static_cast<uint64_t>(std::llround(std::max(0.0, e.lifetime_s) * 1e9)));  // lifetime, 0: forever
    w.Bool(false);        // frame_locked
    w.SequenceLength(0);  // metadata
    w.SequenceLength(0);  // arrows
    w.SequenceLength(e.cubes.size());
    for (const auto& c : e.cubes) {
      Pose(w, c.centre.x, c.centre.y, c.centre.z, QuaternionFromYawPitchRoll(c.yaw, 0, 0));
      Vec3(w, c.size_x, c.size_y, c.size_z);
      Color(w, c.color);
    }
    w.SequenceLength(0);  // spheres
    w.SequenceLength(0);  // cylinders
    w.SequenceLength(e.lines.size());
    for (const auto& l : e.lines) {
      w.U8(0);  // LINE_STRIP
      Pose(w, 0, 0, 0, identity);
      w.F64(l.thickness_m);
      w.Bool(false);  // scale_invariant
      Points(w, l.points);
      Color(w, l.color);
      w.SequenceLength(0);  // colors
      w.SequenceLength(0);  // indices
    }
    w.SequenceLength(e.triangles.size());
    for (const auto& t : e.triangles) {
      Pose(w, 0, 0, 0, identity);
      Points(w, t.points);
      Color(w, t.color);
      w.SequenceLength(0);  // colors
      w.SequenceLength(0);  // indices
    }
    w.SequenceLength(0);  // texts
    w.SequenceLength(0);  // models
  }
  return w.Take();
}

}  // namespace selene::hmi
