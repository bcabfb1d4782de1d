#include "selene/vehicle/power.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::vehicle {
void ValidateSolarPanelParams(const SolarPanelParams& p) {
  SELENE_THROW_UNLESS(std::isfinite(p.max_power_w) && p.max_power_w >= 0, "solar panel max_power_w {} must be >= 0",
                      p.max_power_w);
  SELENE_THROW_UNLESS(p.incidence_exponent > 0 && p.incidence_exponent <= 10,
                      "solar panel incidence_exponent {} must lie in (0, 10]", p.incidence_exponent);
  SELENE_THROW_UNLESS(p.sun_tracking || Norm(p.normal_body) > 1e-9, "solar panel normal must not be zero");
}

void StepSolarPanel(const SolarPanelParams& p, const SolarPanelInput& in, SolarPanelOutput* out) {
  double cos_i = 1.0;
  if (!p.sun_tracking) {
    const double nn = Norm(p.normal_body), ns = Norm(in.sun_dir_body);
    cos_i = ns > 0 ? (p.normal_body[0] * in.sun_dir_body[0] + p.normal_body[1] * in.sun_dir_body[1] +
                      p.normal_body[2] * in.sun_dir_body[2]) / (nn * ns)
                   : 0.0;
  }
  cos_i = std::clamp(cos_i, -1.0, 1.0);
  out->incidence_rad = std::acos(cos_i);
  const double r = kAuKm / std::max(in.sun_distance_km, 1.0);
  out->power_w = cos_i > 0 ? p.max_power_w * r * r * std::pow(cos_i, p.incidence_exponent) *
                                 std::clamp(in.visible_fraction, 0.0, 1.0)
                           : 0.0;
}

void ValidateBatteryParams(const BatteryParams& p) {
  SELENE_THROW_UNLESS(p.capacity_kWh > 0 && p.capacity_kWh < 1e6, "battery capacity_kWh {} must lie in (0, 1e6)",
                      p.capacity_kWh);
  SELENE_THROW_UNLESS(p.max_level > 0 && p.max_level <= 1, "battery max_level {} must lie in (0, 1]", p.max_level);
  SELENE_THROW_UNLESS(p.charge_efficiency > 0 && p.charge_efficiency <= 1,
                      "battery charge_efficiency {} must lie in (0, 1]", p.charge_efficiency);
  SELENE_THROW_UNLESS(p.discharge_efficiency > 0 && p.discharge_efficiency <= 1,
                      "battery discharge_efficiency {} must lie in (0, 1]", p.discharge_efficiency);
  SELENE_THROW_UNLESS(p.initial_soc >= 0 && p.initial_soc <= p.max_level,
                      "battery initial_soc {} must lie in [0, max_level = {}]", p.initial_soc, p.max_level);
}

BatteryState InitialBatteryState(const BatteryParams& p) {
  BatteryState s;
  s.energy_Wh = p.initial_soc * p.capacity_kWh * 1000.0;
  s.empty = s.energy_Wh <= 0;
  return s;
}

void StepBattery(const BatteryParams& p, const BatteryInput& in, BatteryState* s, BatteryOutput* out) {
  const double cap_Wh = p.capacity_kWh * 1000.0, max_Wh = p.max_level * cap_Wh;
  const double hours = in.dt_s / 3600.0;
  // Generation serves the load first; only the difference passes through
  // the battery (and its efficiency).
  const double net_w = std::max(0.0, in.generated_w) - std::max(0.0, in.consumed_w);
  const double served_directly_Wh = std::min(std::max(0.0, in.generated_w), std::max(0.0, in.consumed_w)) * hours;
  s->delivered_Wh += served_directly_Wh;
  if (net_w >= 0) {
    const double offered = net_w * hours * p.charge_efficiency;
    const double stored = std::min(offered, std::max(0.0, max_Wh - s->energy_Wh));
    s->energy_Wh += stored;
    s->charged_Wh += stored;
    s->spilled_Wh += (offered - stored) / p.charge_efficiency;
  } else {
    const double wanted = -net_w * hours;                 // at the load
    const double needed = wanted / p.discharge_efficiency;  // from the cells
    const double drawn = std::min(needed, s->energy_Wh);
    s->energy_Wh -= drawn;
    s->delivered_Wh += drawn * p.discharge_efficiency;
    s->unmet_Wh += (needed - drawn) * p.discharge_efficiency;
  }
  s->empty = s->energy_Wh <= 1e-9 * cap_Wh;
  out->soc = s->energy_Wh / cap_Wh;
  out->empty = s->empty;
}

void ValidateConsumerParams(const ConsumerParams& p) {
  SELENE_THROW_UNLESS(p.mass_kg > 0 && p.mass_kg < 1e6, "consumer mass_kg {} must lie in (0, 1e6)", p.mass_kg);
  SELENE_THROW_UNLESS(p.gravity_m_s2 > 0 && p.gravity_m_s2 < 30, "consumer gravity_m_s2 {} must lie in (0, 30)",
                      p.gravity_m_s2);
  SELENE_THROW_UNLESS(p.rolling_resistance_fraction >= 0 && p.rolling_resistance_fraction < 1,
                      "consumer rolling_resistance_fraction {} must lie in [0, 1)", p.rolling_resistance_fraction);
  SELENE_THROW_UNLESS(p.hotel_load_w >= 0 && p.hotel_load_w < 1e6, "consumer hotel_load_w {} must lie in [0, 1e6)",
                      p.hotel_load_w);
}

void StepConsumer(const ConsumerParams& p, const ConsumerInput& in, ConsumerOutput* out) {
  const double weight = p.mass_kg * p.gravity_m_s2;
  out->rolling_w = p.rolling_resistance_fraction * weight * std::abs(in.horizontal_speed_m_s);
  out->climbing_w = weight * std::max(0.0, in.vertical_speed_m_s);
  out->hotel_w = p.hotel_load_w;
  out->power_w = out->rolling_w + out->climbing_w + out->hotel_w;
}

}  // namespace selene::vehicle
