// The thermal part of a mission: the regolith column under the rover
// (regolith_thermal.h, spun up at the site before the run starts) and the
// rover's lumped nodes (rover_thermal.h), stepped once a tick from the
// mission's sky. The kinematic rover stands level with its body x axis east
// (the body frame is the site's east, north, up) [assumed: it has no heading].
// The heaters' power is the Output the power model's consumer adds to its
// load; the battery's own losses heat the battery node.
#pragma once

#include <cstdint>

#include "selene/vehicle/power.h"
#include "selene/vehicle/regolith_thermal.h"
#include "selene/vehicle/rover_thermal.h"

namespace selene::vehicle {

struct MissionThermalParams {
  RoverThermalParams rover = DefaultRoverThermalParams();
  RegolithParams regolith;
  RegolithSpinUp spin;
  // the ground's column is stepped once this much simulated time has
  // gathered (its fastest mode, the surface node's radiative one, takes
  // ~80 s at noon; the implicit step is stable at any dt) [assumed]
  double ground_step_s = 60.0;
};

struct MissionThermalState {
  RegolithState ground;
  RegolithOutput ground_now;    // its latest step's output
  double ground_pending_s = 0;  // simulated time since that step
  RoverThermalState rover;
};

struct MissionThermalInput {
  double dt_s = 0;
  Vec3 sun_enu{0, 0, -1};  // unit vector to the Sun, site east/north/up
  double sun_distance_km = kAuKm;
  double sun_visible = 0;  // 0..1: horizon and eclipse
  Vec3 earth_enu{0, 0, -1};
  bool earth_visible = false;
  double battery_loss_W = 0;
  bool heater_power_available = true;
};

struct MissionThermalOutput {
  RoverThermalOutput rover;
  RegolithOutput ground;
};

// Spins the regolith column up at (lat, lon) for p.spin lunations before
// epoch_tai_ns. Throws selene::Error (the site, or a spin-up outside the
// ephemeris' range, named) and for bad p.
MissionThermalState InitialMissionThermalState(const MissionThermalParams& p, double lat_deg, double lon_deg,
                                               int64_t epoch_tai_ns);

void StepMissionThermal(const MissionThermalParams& p, const MissionThermalInput& in, MissionThermalState* s,
                        MissionThermalOutput* out);

// Heat the battery gives off for a charge/discharge through it (W): what its
// efficiencies lose, the balance of generation against load.
double BatteryLossW(const BatteryParams& b, double generated_w, double consumed_w);

}  // namespace selene::vehicle
