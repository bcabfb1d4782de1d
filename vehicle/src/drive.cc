#include "selene/vehicle/drive.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "selene/runtime/check.h"

namespace selene::vehicle {

void ValidateDriveParams(const DriveParams& p) {
  ValidateDcMotorParams(p.motor);
  SELENE_THROW_UNLESS(std::isfinite(p.speed_kp_V_s_rad) && p.speed_kp_V_s_rad >= 0,
                      "drive speed_kp_V_s_rad = {} must be >= 0", p.speed_kp_V_s_rad);
  SELENE_THROW_UNLESS(std::isfinite(p.speed_ki_V_rad) && p.speed_ki_V_rad >= 0, "drive speed_ki_V_rad = {} must be >= 0",
                      p.speed_ki_V_rad);
  SELENE_THROW_UNLESS(std::isfinite(p.integral_limit_rad) && p.integral_limit_rad > 0,
                      "drive integral_limit_rad = {} must be positive", p.integral_limit_rad);
}

namespace {
// The geared motor's torque at the output at a voltage and output speed.
double DriveTorqueAt(const DcMotorParams& mot, double volt, double w) {
  DcMotorState scratch;
  DcMotorOutput o;
  DcMotorInput in;
  in.voltage = volt;
  in.speed_imposed = true;
  in.output_speed = w;
  StepDcMotor(mot, in, 0, &scratch, &o);
  return o.output_torque;
}
}  // namespace

void StepDrive(const DriveParams& p, const DriveInput& in, DriveState* s, DriveOutput* out) {
  const DcMotorParams& mot = p.motor;
  const double w = in.wheel_speed_rad_s, wt = in.target_speed_rad_s;
  const double err = wt - w;
  s->speed_integral_rad = std::clamp(s->speed_integral_rad + err * in.dt_s, -p.integral_limit_rad, p.integral_limit_rad);
  const double feed_forward = mot.winding == DcMotorWinding::kSeries ? 0.0 : mot.back_emf_constant * wt * mot.gear_ratio;
  // the speed loop's voltage for a wheel speed (the integral as it stands)
  const auto loop_voltage = [&](double speed) {
    return feed_forward + p.speed_kp_V_s_rad * (wt - speed) + p.speed_ki_V_rad * s->speed_integral_rad;
  };
  const auto clamped_voltage = [&](double speed) {
    return std::clamp(loop_voltage(speed), -mot.max_voltage, mot.max_voltage);
  };
  double volt = clamped_voltage(w);
  double w_eval = w;
  if (p.wheel_inertia_kg_m2 > 0) {
    // the drive's damping at the wheel (back EMF and the loop's
    // proportional gain) without its limits and without the gearbox's
    // loss, whose switch between driving and back-driven at zero speed is
    // a step, not a damping; by a difference of a thousandth of the speed
    // scale
    DcMotorParams unlimited = mot;
    unlimited.max_current = unlimited.max_voltage = 1e300;
    unlimited.gear_efficiency = 1;
    const double h = 1e-3 * std::max(1.0, std::abs(w));
    const double c = std::max(0.0, (DriveTorqueAt(unlimited, loop_voltage(w), w) -
                                    DriveTorqueAt(unlimited, loop_voltage(w + h), w + h)) /
                                       h);
    if (c * in.dt_s > kDriveExplicitLimit * p.wheel_inertia_kg_m2) {
      // backward Euler on the wheel under the drive and the ground: the end
      // speed w1 = w + dt (tau(w1) + tau_ground) / I, by bisection between
      // w and the explicit step's end (tau falls with speed, so the root
      // lies there)
      const double dt_i = in.dt_s / p.wheel_inertia_kg_m2;
      const auto torque = [&](double speed) { return DriveTorqueAt(mot, clamped_voltage(speed), speed); };
      double lo = w, hi = w + dt_i * (torque(w) + in.ground_torque_N_m);
      if (lo > hi) std::swap(lo, hi);
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (mid - w - dt_i * (torque(mid) + in.ground_torque_N_m) < 0 ? lo : hi) = mid;
      }
      w_eval = 0.5 * (lo + hi);
      volt = clamped_voltage(w_eval);
    }
  }
  DcMotorInput min;
  min.voltage = volt;
  min.speed_imposed = true;
  min.output_speed = w_eval;
  StepDcMotor(mot, min, in.dt_s, &s->motor, &out->motor);
  out->joint_torque_N_m = out->motor.output_torque;
}

}  // namespace selene::vehicle
