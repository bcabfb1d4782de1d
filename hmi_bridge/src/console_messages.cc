#include "selene/hmi/console_messages.h"

#include <cmath>

#include <nlohmann/json.hpp>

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
  return {{"/camera/delayed", "foxglove.CompressedImage", image},
          {"/camera/predicted", "foxglove.CompressedImage", image},
          {"/odom", "selene.Odometry", odom},
          {"/odom/predicted", "selene.Odometry", odom},
          {"/power", "selene.Power", power},
          {"/los", "selene.LineOfSight", los},
          {"/link", "selene.LinkStatus", link},
          {"/validation", "selene.ValidationEvent", validation},
          {"/map", "selene.PlanView", map}};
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
