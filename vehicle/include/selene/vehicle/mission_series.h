// A mission's time series, one sample per sample period (a simulated
// second): where the rover was, how far and how fast it had driven, the
// terrain's slope under it, its wheels' slip, line of sight to the base,
// the energy consumed and the battery's state of charge. Memory for the
// whole run is reserved up front (Reserve); Append never allocates within
// it and drops what lies beyond it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace selene::vehicle {

struct MissionSample {
  double t_h = 0;
  double consumed_kWh = 0, soc = 0;
  float x_m = 0, y_m = 0, z_m = 0;  // terrain frame, the ground point
  float distance_m = 0, speed_m_s = 0;  // horizontal speed
  float slope_deg = 0;  // NaN off the terrain or over a hole
  float slip = 0;       // mean |slip| of the six wheels (0: kinematic rover)
  int8_t los = -1;      // 1 visible, 0 blocked, -1 not computed
  // thermal.enabled: the battery's and the avionics' temperatures, the
  // heaters' power and the regolith's surface temperature under the rover
  float battery_K = 0, avionics_K = 0, heater_W = 0, ground_K = 0;
};

struct MissionSeries {
  std::vector<double> t_h, consumed_kWh, soc;
  std::vector<float> x_m, y_m, z_m, distance_m, speed_m_s, slope_deg, slip;
  std::vector<float> battery_K, avionics_K, heater_W, ground_K;
  std::vector<int8_t> los;
  size_t capacity = 0;  // samples reserved

  void Reserve(size_t samples);
  void Append(const MissionSample& s);
  size_t size() const { return t_h.size(); }
};

}  // namespace selene::vehicle
