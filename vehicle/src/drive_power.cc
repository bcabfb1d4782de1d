#include "selene/vehicle/drive_power.h"

#include <algorithm>
#include <cmath>

namespace selene::vehicle {

void DrivePower(const DcMotorParams& m, const DrivePowerInput& in, DrivePowerOutput* out) {
  *out = {};
  const double weight = in.mass_kg * in.gravity_m_s2;
  const double force = (in.rolling_resistance_fraction * weight * std::cos(in.grade_rad) +
                        weight * std::sin(in.grade_rad)) / static_cast<double>(in.wheels);
  const double v = std::abs(in.speed_m_s);
  if (v <= 0) return;
  const double wheel_w = v / in.wheel_radius_m, motor_w = wheel_w * m.gear_ratio;
  // motor torque for the axle torque; braking is not recovered
  const double axle = std::max(0.0, force) * in.wheel_radius_m;
  const double tau_m = axle / (m.gear_ratio * m.gear_efficiency);
  const bool series = m.winding == DcMotorWinding::kSeries;
  const double i = series ? std::sqrt((tau_m + m.damping * motor_w) / m.field_inductance)
                          : (tau_m + m.damping * motor_w) / m.torque_constant;
  const double volt = series ? i * (m.resistance_ohm + m.field_inductance * motor_w)
                             : m.resistance_ohm * i + m.back_emf_constant * motor_w;
  out->motor_current = i;
  out->motor_voltage = volt;
  out->over_limit = i > m.max_current || volt > m.max_voltage;
  out->electrical_w = static_cast<double>(in.wheels) * std::max(0.0, volt * i);
  out->mechanical_w = static_cast<double>(in.wheels) * axle * wheel_w;
}

}  // namespace selene::vehicle
