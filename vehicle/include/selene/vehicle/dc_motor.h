// Brushed DC motor with a lumped gearbox (seed 000 section III: "DC motors
// with damping and back EMF ... armature resistance, current and torque
// constants"). Armature inductance is neglected (electrical time constant
// well below the step); the rotor's inertia is integrated semi-implicitly.
//
//   V = R i + Ke w            (armature)
//   tau_m = Kt i - b w        (torque at the motor shaft)
//   J dw/dt = tau_m - tau_load / (N eta)   (driving; back-driven: eta -> 1/eta)
//
// w is the motor shaft speed (rad/s), N the gear ratio (motor turns per
// output turn), eta the gearbox efficiency. Voltage and current are clamped
// to their limits. Units SI.
//
// Windings: a permanent-magnet or shunt motor has a constant field (Kt, Ke
// as above). A series-wound motor (the Apollo LRV's traction motors) carries
// the armature current through its field: with the field's mutual
// inductance L (N m/A^2 = V s/(rad A)), unsaturated,
//   tau_m = L i^2 - b w,   V = i (R + L w)
// (Fitzgerald, Kingsley and Umans, Electric Machinery, 6th ed., ch. 7, the
// series machine's torque and EMF with the flux proportional to the
// current); its direction is set by a reversing switch on the field, which
// here follows the commanded voltage's sign.
//
// Two couplings to the load: free (the rotor's speed is a state, the load a
// torque) and rigid (speed_imposed: the motor geared without backlash to a
// wheel of the multibody, whose speed the multibody integrates with the
// rotor's inertia reflected into the wheel's, N^2 J). Rigid, the step is
// quasi-static at the imposed speed: the current from the armature
// equation, clamped to its limit, which leaves the voltage R i + E (the
// drive's chopper lowers its duty cycle).
#pragma once

namespace selene::vehicle {

enum class DcMotorWinding {
  kPermanentMagnet,  // also a shunt motor on a fixed supply: constant field, Kt and Ke
  kSeries,           // field in series with the armature: field_inductance
};

struct DcMotorParams {
  DcMotorWinding winding = DcMotorWinding::kPermanentMagnet;
  double field_inductance = 0.0;   // series winding only: L, N m / A^2
  double resistance_ohm = 0.5;
  double torque_constant = 0.05;   // Kt, N m / A
  double back_emf_constant = 0.05; // Ke, V s / rad
  double damping = 1e-5;           // b, N m s / rad
  double rotor_inertia = 1e-4;     // J, kg m^2 (rotor and gear input)
  double max_voltage = 48.0;       // V
  double max_current = 20.0;       // A
  double gear_ratio = 100.0;       // N
  double gear_efficiency = 0.9;    // eta
};

struct DcMotorState {
  double speed = 0.0;    // motor shaft, rad/s
  double angle = 0.0;    // output shaft, rad
  double current = 0.0;  // A
  double electrical_energy_J = 0.0;  // integral of V i
  double output_work_J = 0.0;        // integral of output torque x output speed
  double copper_loss_J = 0.0, damping_loss_J = 0.0, gear_loss_J = 0.0;
  double kinetic_energy_J = 0.0;     // of the rotor, 1/2 J w^2
};

struct DcMotorInput {
  double voltage = 0.0;      // commanded; clamped to +-max_voltage
  double load_torque = 0.0;  // at the output shaft, opposing positive rotation (free coupling)
  bool speed_imposed = false;  // rigid coupling: the output shaft turns at output_speed
  double output_speed = 0.0;   // rad/s (rigid coupling)
};

struct DcMotorOutput {
  double voltage = 0.0, current = 0.0;  // at the terminals (rigid: what the current limit leaves)
  double output_torque = 0.0;  // delivered to the load
  double output_speed = 0.0;   // rad/s
  double electrical_power = 0.0;
  // where the power goes (W): the armature's copper, the rotor's viscous
  // damping and the gearbox (motor side minus output side)
  double copper_loss_power = 0.0, damping_loss_power = 0.0, gear_loss_power = 0.0;
};

void ValidateDcMotorParams(const DcMotorParams& p);  // throws selene::Error naming the field
void StepDcMotor(const DcMotorParams& p, const DcMotorInput& in, double dt, DcMotorState* s, DcMotorOutput* out);

// Closed-form steady state for a constant voltage and load (no limits
// active): the motor speed and current where tau_m balances the load
// (a series winding: the root of L V^2 / (R + L w)^2 - b w = tau_l / (N eta),
// by bisection; speed 0 where the load stalls it).
struct DcMotorSteadyState {
  double speed = 0.0, current = 0.0;
};
DcMotorSteadyState DcMotorSteady(const DcMotorParams& p, double voltage, double load_torque);

}  // namespace selene::vehicle
