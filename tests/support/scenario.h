// A scenario file for a test, built by keys rather than written out as a
// YAML string:
//
//   const fs::path s = selene_test::Scenario()
//                          .Time(0.01, 90)
//                          .Batch()
//                          .Waypoints("w.csv", 1.5)
//                          .Multibody(selene_test::LerVehicle())
//                          .Set("power.enabled", true)
//                          .Write(dir / "s.yaml");
//
// Keys are the scenario's dotted keys (`selene scenario schema`); the file
// holds them as nested block mappings in the order they were first set (a
// key set again keeps its place and takes the new value). Nothing is
// checked here: selene checks the file as it checks any other, so a test of
// a bad key or value can write one.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace selene_test {

// The shipped LER vehicle file (vehicle/models/ler.yaml) of this checkout.
std::string LerVehicle();

class Scenario {
 public:
  // key = value; a string is written as a YAML scalar (quoted where YAML
  // would read it otherwise), a number in its shortest exact form.
  Scenario& Set(const std::string& key, const std::string& value);
  Scenario& Set(const std::string& key, const char* value) { return Set(key, std::string(value)); }
  Scenario& Set(const std::string& key, double value);
  Scenario& Set(const std::string& key, int value) { return Set(key, static_cast<double>(value)); }
  Scenario& Set(const std::string& key, bool value);

  // The keys most tests set.
  Scenario& Time(double step_s, double duration_s);     // time.step_s, time.duration_s
  Scenario& Epoch(const std::string& utc);               // time.epoch_utc
  Scenario& Batch() { return Set("loop.mode", "batch"); }
  Scenario& Realtime() { return Set("loop.mode", "realtime"); }
  Scenario& Site(double lat_deg, double lon_deg);        // site.lat_deg, site.lon_deg
  Scenario& Terrain(const std::string& cache);           // terrain.cache
  Scenario& Waypoints(const std::string& file, double speed_m_s);  // traverse.waypoints_file, .speed_m_s
  Scenario& Multibody(const std::string& vehicle_file);  // rover.model multibody, rover.vehicle_file
  Scenario& ExternalCommand() { return Set("rover.command", "external"); }

  std::string Yaml() const;
  // Writes Yaml() to file (its folder created) and returns file.
  std::filesystem::path Write(const std::filesystem::path& file) const;

 private:
  struct Node {
    std::string name, value;  // value: a leaf's scalar
    std::vector<Node> children;
  };
  // the value of a dotted key's leaf, made where missing
  std::string* Leaf(const std::string& key);
  static void Emit(const Node& n, int indent, std::string* out);
  Node root_;
};

}  // namespace selene_test
