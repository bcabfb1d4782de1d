#include "selene/vehicle/mission_series.h"

namespace selene::vehicle {

void MissionSeries::Reserve(size_t samples) {
  capacity = samples;
  for (auto* v : {&t_h, &consumed_kWh, &soc}) v->reserve(samples);
  for (auto* v : {&x_m, &y_m, &z_m, &distance_m, &speed_m_s, &slope_deg, &slip, &battery_K, &avionics_K,
                  &heater_W, &ground_K})
    v->reserve(samples);
  los.reserve(samples);
}

void MissionSeries::Append(const MissionSample& s) {
  if (t_h.size() >= capacity) return;
  t_h.push_back(s.t_h);
  consumed_kWh.push_back(s.consumed_kWh);
  soc.push_back(s.soc);
  x_m.push_back(s.x_m);
  y_m.push_back(s.y_m);
  z_m.push_back(s.z_m);
  distance_m.push_back(s.distance_m);
  speed_m_s.push_back(s.speed_m_s);
  slope_deg.push_back(s.slope_deg);
  slip.push_back(s.slip);
  los.push_back(s.los);
  battery_K.push_back(s.battery_K);
  avionics_K.push_back(s.avionics_K);
  heater_W.push_back(s.heater_W);
  ground_K.push_back(s.ground_K);
}

}  // namespace selene::vehicle
