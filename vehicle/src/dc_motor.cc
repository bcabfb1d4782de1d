#include "selene/vehicle/dc_motor.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::vehicle {

void ValidateDcMotorParams(const DcMotorParams& p) {
  const auto positive = [](double v, const char* name) {
    SELENE_THROW_UNLESS(std::isfinite(v) && v > 0, "motor {} = {} must be positive", name, v);
  };
  positive(p.resistance_ohm, "resistance_ohm");
  positive(p.torque_constant, "torque_constant");
  positive(p.back_emf_constant, "back_emf_constant");
  positive(p.rotor_inertia, "rotor_inertia");
  positive(p.max_voltage, "max_voltage");
  positive(p.max_current, "max_current");
  positive(p.gear_ratio, "gear_ratio");
  SELENE_THROW_UNLESS(std::isfinite(p.damping) && p.damping >= 0, "motor damping = {} must be >= 0", p.damping);
  SELENE_THROW_UNLESS(p.gear_efficiency > 0 && p.gear_efficiency <= 1, "motor gear_efficiency = {} must lie in (0, 1]",
                      p.gear_efficiency);
}

void StepDcMotor(const DcMotorParams& p, const DcMotorInput& in, double dt, DcMotorState* s, DcMotorOutput* out) {
  const double v = std::clamp(in.voltage, -p.max_voltage, p.max_voltage);
  const double n = p.gear_ratio, eta = p.gear_efficiency;
  // The load reflected to the motor shaft: through the gearbox it costs
  // 1/eta when the motor drives it, and returns eta when it back-drives.
  const auto reflected = [&](double w) {
    const bool driving = in.load_torque * w >= 0;
    return in.load_torque / n / (driving ? eta : 1.0 / eta);
  };
  // Semi-implicit: the back-EMF and damping terms at the new speed, so
  // stiff motors (large Kt Ke / R J) stay stable at large steps.
  const double a = p.torque_constant * p.back_emf_constant / p.resistance_ohm + p.damping;
  const double drive = p.torque_constant * v / p.resistance_ohm;
  double w_new = (p.rotor_inertia * s->speed + dt * (drive - reflected(s->speed))) / (p.rotor_inertia + dt * a);
  double i = (v - p.back_emf_constant * w_new) / p.resistance_ohm;
  if (std::abs(i) > p.max_current) {
    // current limit: torque at the limit, speed from the torque balance
    i = std::copysign(p.max_current, i);
    w_new = (p.rotor_inertia * s->speed + dt * (p.torque_constant * i - reflected(s->speed))) /
            (p.rotor_inertia + dt * p.damping);
  }
  const double w_mid = 0.5 * (s->speed + w_new);
  const double tau_load_motor = reflected(s->speed);
  // energy bookkeeping over the step
  s->electrical_energy_J += v * i * dt;
  s->copper_loss_J += i * i * p.resistance_ohm * dt;
  s->damping_loss_J += p.damping * w_new * w_mid * dt;
  s->output_work_J += in.load_torque * (w_mid / n) * dt;
  s->gear_loss_J += (tau_load_motor * w_mid - in.load_torque * w_mid / n) * dt;
  s->speed = w_new;
  s->current = i;
  s->angle += w_mid / n * dt;
  s->kinetic_energy_J = 0.5 * p.rotor_inertia * w_new * w_new;
  out->voltage = v;
  out->current = i;
  out->output_speed = w_new / n;
  out->output_torque = (p.torque_constant * i - p.damping * w_new) * n * (in.load_torque * w_new >= 0 ? eta : 1 / eta);
  out->electrical_power = v * i;
}

DcMotorSteadyState DcMotorSteady(const DcMotorParams& p, double voltage, double load_torque) {
  // Kt (V - Ke w) / R - b w = tau_l / (N eta)  ->  w
  const double tau = load_torque / (p.gear_ratio * p.gear_efficiency);
  const double w = (p.torque_constant * voltage / p.resistance_ohm - tau) /
                   (p.torque_constant * p.back_emf_constant / p.resistance_ohm + p.damping);
  return {w, (voltage - p.back_emf_constant * w) / p.resistance_ohm};
}

}  // namespace selene::vehicle
