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
  if (p.winding == DcMotorWinding::kSeries) positive(p.field_inductance, "field_inductance (series winding)");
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

namespace {

// The rigid coupling: quasi-static at the imposed output speed w (rad/s).
void StepDcMotorGeared(const DcMotorParams& p, double v, double w, double dt, DcMotorState* s, DcMotorOutput* out) {
  const double n = p.gear_ratio, eta = p.gear_efficiency;
  const double motor_w = w * n;
  double amp = 0, volt = 0, tau_m = 0;
  if (p.winding == DcMotorWinding::kSeries) {
    // V = i (R + s L w): the reversing switch s follows the command; where
    // the motor is driven backwards fast enough to cancel R (plugging) the
    // current limit holds
    const double sw = v >= 0 ? 1.0 : -1.0;
    const double den = p.resistance_ohm + sw * p.field_inductance * motor_w;
    amp = den > 0 ? std::clamp(v / den, -p.max_current, p.max_current) : (v == 0 ? 0.0 : sw * p.max_current);
    volt = amp * den;
    tau_m = sw * p.field_inductance * amp * amp - p.damping * motor_w;
  } else {
    amp = std::clamp((v - p.back_emf_constant * motor_w) / p.resistance_ohm, -p.max_current, p.max_current);
    volt = p.resistance_ohm * amp + p.back_emf_constant * motor_w;  // what the limit leaves
    tau_m = p.torque_constant * amp - p.damping * motor_w;
  }
  const bool driving = tau_m * w >= 0;
  const double tau_out = tau_m * n * (driving ? eta : 1.0 / eta);
  out->voltage = volt;
  out->current = amp;
  out->output_torque = tau_out;
  out->output_speed = w;
  out->electrical_power = volt * amp;
  out->copper_loss_power = amp * amp * p.resistance_ohm;
  out->damping_loss_power = p.damping * motor_w * motor_w;
  out->gear_loss_power = tau_m * motor_w - tau_out * w;
  s->electrical_energy_J += out->electrical_power * dt;
  s->copper_loss_J += out->copper_loss_power * dt;
  s->damping_loss_J += out->damping_loss_power * dt;
  s->gear_loss_J += out->gear_loss_power * dt;
  s->output_work_J += tau_out * w * dt;
  s->speed = motor_w;
  s->current = amp;
  s->angle += w * dt;
  s->kinetic_energy_J = 0.5 * p.rotor_inertia * motor_w * motor_w;
}

}  // namespace

void StepDcMotor(const DcMotorParams& p, const DcMotorInput& in, double dt, DcMotorState* s, DcMotorOutput* out) {
  const double v = std::clamp(in.voltage, -p.max_voltage, p.max_voltage);
  if (in.speed_imposed) {
    StepDcMotorGeared(p, v, in.output_speed, dt, s, out);
    return;
  }
  const double n = p.gear_ratio, eta = p.gear_efficiency;
  // The load reflected to the motor shaft: through the gearbox it costs
  // 1/eta when the motor drives it, and returns eta when it back-drives.
  const auto reflected = [&](double w) {
    const bool driving = in.load_torque * w >= 0;
    return in.load_torque / n / (driving ? eta : 1.0 / eta);
  };
  if (p.winding == DcMotorWinding::kSeries) {
    // explicit in the current (it depends on the speed nonlinearly): i from
    // the present speed, the damping semi-implicit
    const double sw = v >= 0 ? 1.0 : -1.0;
    const double den = p.resistance_ohm + sw * p.field_inductance * s->speed;
    const double i = den > 0 ? std::clamp(v / den, -p.max_current, p.max_current) : (v == 0 ? 0.0 : sw * p.max_current);
    const double tau_e = sw * p.field_inductance * i * i;
    const double w_new = (p.rotor_inertia * s->speed + dt * (tau_e - reflected(s->speed))) / (p.rotor_inertia + dt * p.damping);
    const double w_mid = 0.5 * (s->speed + w_new);
    const double volt = i * den;
    const double tau_m = tau_e - p.damping * w_new;
    out->voltage = volt;
    out->current = i;
    out->output_speed = w_new / n;
    out->output_torque = tau_m * n * (in.load_torque * w_new >= 0 ? eta : 1 / eta);
    out->electrical_power = volt * i;
    out->copper_loss_power = i * i * p.resistance_ohm;
    out->damping_loss_power = p.damping * w_new * w_mid;
    out->gear_loss_power = reflected(s->speed) * w_mid - in.load_torque * w_mid / n;
    s->electrical_energy_J += out->electrical_power * dt;
    s->copper_loss_J += out->copper_loss_power * dt;
    s->damping_loss_J += out->damping_loss_power * dt;
    s->output_work_J += in.load_torque * (w_mid / n) * dt;
    s->gear_loss_J += out->gear_loss_power * dt;
    s->speed = w_new;
    s->current = i;
    s->angle += w_mid / n * dt;
    s->kinetic_energy_J = 0.5 * p.rotor_inertia * w_new * w_new;
    return;
  }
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
  out->copper_loss_power = i * i * p.resistance_ohm;
  out->damping_loss_power = p.damping * w_new * w_mid;
  out->gear_loss_power = tau_load_motor * w_mid - in.load_torque * w_mid / n;
}

DcMotorSteadyState DcMotorSteady(const DcMotorParams& p, double voltage, double load_torque) {
  // Kt (V - Ke w) / R - b w = tau_l / (N eta)  ->  w
  const double tau = load_torque / (p.gear_ratio * p.gear_efficiency);
  if (p.winding == DcMotorWinding::kSeries) {
    // L V^2 / (R + L w)^2 - b w = tau falls with w >= 0: bisection
    const auto excess = [&](double w) {
      const double i = voltage / (p.resistance_ohm + p.field_inductance * w);
      return p.field_inductance * i * i - p.damping * w - tau;
    };
    if (excess(0) <= 0) return {0, voltage / p.resistance_ohm};  // stalled
    double lo = 0, hi = 1;
    while (excess(hi) > 0 && hi < 1e9) hi *= 2;
    for (int k = 0; k < 200; ++k) (excess(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
    const double w = 0.5 * (lo + hi);
    return {w, voltage / (p.resistance_ohm + p.field_inductance * w)};
  }
  const double w = (p.torque_constant * voltage / p.resistance_ohm - tau) /
                   (p.torque_constant * p.back_emf_constant / p.resistance_ohm + p.damping);
  return {w, (voltage - p.back_emf_constant * w) / p.resistance_ohm};
}

}  // namespace selene::vehicle
