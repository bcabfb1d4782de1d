#include "selene/vehicle/mission_thermal.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {
}  // namespace

MissionThermalState InitialMissionThermalState(const MissionThermalParams& p, double lat_deg, double lon_deg,
                                               int64_t epoch_tai_ns) {
  ValidateRoverThermalParams(p.rover);
  MissionThermalState s;
  SELENE_THROW_UNLESS(p.ground_step_s > 0 && p.ground_step_s <= 3600, "thermal ground_step_s {} must lie in (0, 3600]",
                      p.ground_step_s);
  RegolithAtSite g = ComputeRegolithAtSite(p.regolith, {lat_deg, lon_deg, 0.0, 0.0}, epoch_tai_ns, p.spin);
  s.ground = std::move(g.state);
  s.ground_now = g.output;
  s.rover = InitialRoverThermalState(p.rover);
  return s;
}

void StepMissionThermal(const MissionThermalParams& p, const MissionThermalInput& in, MissionThermalState* s,
                        MissionThermalOutput* out) {
  const double au = kAuKm / std::max(in.sun_distance_km, 1.0);
  const double solar = kSolarConstant * au * au;
  const double cos_ground = std::clamp(in.sun_enu[2], 0.0, 1.0);
  const double visible = std::clamp(in.sun_visible, 0.0, 1.0);
  // the ground under the rover: flat, lit as the rover is (its own shadow
  // on the ground is left out [assumed])
  RegolithInput g;
  g.solar_W_m2 = solar * cos_ground * visible;
  g.incidence_rad = std::acos(cos_ground);
  s->ground_pending_s += in.dt_s;
  if (s->ground_pending_s >= p.ground_step_s) {
    g.dt_s = s->ground_pending_s;
    StepRegolith(p.regolith, g, &s->ground, &s->ground_now);
    s->ground_pending_s = 0;
  }
  out->ground = s->ground_now;

  // the Earth's phase from the Moon: the Sun is far enough that the
  // Sun-Earth-Moon angle is pi less the Sun-Moon-Earth one
  const double elong = std::acos(std::clamp(Dot(in.sun_enu, in.earth_enu), -1.0, 1.0));
  const Earthshine es = ComputeEarthshine(384400.0, std::numbers::pi - elong, solar);  // mean distance [sourced]

  RoverThermalInput r;
  r.dt_s = in.dt_s;
  r.sun_dir_body = in.sun_enu;  // body = east, north, up
  r.solar_W_m2 = solar;
  r.sun_visible = in.sun_enu[2] > 0 ? visible : 0.0;
  r.up_body = {0, 0, 1};
  r.ground_temperature_K = out->ground.surface_temperature_K;
  r.ground_reflected_W_m2 = RegolithAlbedo(p.regolith, g.incidence_rad) * g.solar_W_m2;
  r.earth_dir_body = in.earth_enu;
  r.earth_reflected_W_m2 = es.reflected_W_m2;
  r.earth_infrared_W_m2 = es.infrared_W_m2;
  r.earth_visible = in.earth_visible ? 1.0 : 0.0;
  r.battery_loss_W = in.battery_loss_W;
  r.heater_power_available = in.heater_power_available;
  StepRoverThermal(p.rover, r, &s->rover, &out->rover);
}

double BatteryLossW(const BatteryParams& b, double generated_w, double consumed_w) {
  const double net = generated_w - consumed_w;
  // charging stores eta_c of the surplus; discharging draws net / eta_d
  return net >= 0 ? net * (1.0 - b.charge_efficiency) : -net * (1.0 / b.discharge_efficiency - 1.0);
}

}  // namespace selene::vehicle
