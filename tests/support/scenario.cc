#include "scenario.h"

#include <charconv>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "support.h"

namespace selene_test {
namespace {

// A string YAML would not read back as itself (a number, a boolean, null,
// a flow or block indicator, a comment, surrounding blanks) is quoted.
std::string Scalar(const std::string& s) {
  bool quote = s.empty() || s.front() == ' ' || s.back() == ' ' || s == "true" || s == "false" || s == "null" ||
               s == "~" || s.find_first_of(":#{}[],&*!|>'\"%@`") != std::string::npos;
  double number = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), number);
  if (ec == std::errc() && end == s.data() + s.size()) quote = true;
  if (!quote) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string LerVehicle() { return SourceDir() + "/vehicle/models/ler.yaml"; }

std::string* Scenario::Leaf(const std::string& key) {
  Node* n = &root_;
  for (size_t from = 0;;) {
    const size_t dot = key.find('.', from);
    const std::string name = key.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (name.empty()) throw std::invalid_argument("scenario key '" + key + "' has an empty part");
    if (!n->value.empty()) throw std::invalid_argument("scenario key '" + key + "' is below a value");
    Node* child = nullptr;
    for (Node& c : n->children)
      if (c.name == name) child = &c;
    if (!child) {
      n->children.push_back({name, "", {}});
      child = &n->children.back();
    }
    n = child;
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  if (!n->children.empty()) throw std::invalid_argument("scenario key '" + key + "' holds other keys");
  return &n->value;
}

Scenario& Scenario::Set(const std::string& key, const std::string& value) {
  *Leaf(key) = Scalar(value);
  return *this;
}

Scenario& Scenario::Set(const std::string& key, double value) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) throw std::invalid_argument("scenario key '" + key + "': the number cannot be written");
  Leaf(key)->assign(buf, end);
  return *this;
}

Scenario& Scenario::Set(const std::string& key, bool value) {
  *Leaf(key) = value ? "true" : "false";
  return *this;
}

Scenario& Scenario::Time(double step_s, double duration_s) {
  return Set("time.step_s", step_s).Set("time.duration_s", duration_s);
}

Scenario& Scenario::Epoch(const std::string& utc) { return Set("time.epoch_utc", utc); }

Scenario& Scenario::Site(double lat_deg, double lon_deg) {
  return Set("site.lat_deg", lat_deg).Set("site.lon_deg", lon_deg);
}

Scenario& Scenario::Terrain(const std::string& cache) { return Set("terrain.cache", cache); }

Scenario& Scenario::Waypoints(const std::string& file, double speed_m_s) {
  return Set("traverse.waypoints_file", file).Set("traverse.speed_m_s", speed_m_s);
}

Scenario& Scenario::Multibody(const std::string& vehicle_file) {
  return Set("rover.model", "multibody").Set("rover.vehicle_file", vehicle_file);
}

void Scenario::Emit(const Node& n, int indent, std::string* out) {
  for (const Node& c : n.children) {
    out->append(static_cast<size_t>(indent), ' ');
    *out += c.name + ":";
    if (c.children.empty()) {
      *out += " " + c.value + "\n";
    } else {
      *out += "\n";
      Emit(c, indent + 2, out);
    }
  }
}

std::string Scenario::Yaml() const {
  std::string out;
  Emit(root_, 0, &out);
  return out;
}

std::filesystem::path Scenario::Write(const std::filesystem::path& file) const {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream f(file);
  f << Yaml();
  if (!f) throw std::runtime_error("cannot write " + file.string());
  return file;
}

}  // namespace selene_test
