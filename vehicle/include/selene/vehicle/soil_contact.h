// The wheel-soil model behind WheelContact (seed 000 section III: a model
// "based on the Terzaghi model" with a "Hunter Crossley spring damper"
// dynamic equivalent whose states are the deflection and its rate).
//
// Quasi-static stresses of a rigid wheel in deformable soil, after Bekker
// and Wong & Reece (J.Y. Wong, Theory of Ground Vehicles, ch. 2; Wong and
// Reece, J. Terramechanics 4(1) and 4(2), 1967), with the lateral shear of
// Ishigami et al. (J. Field Robotics 24(3), 2007):
//   angles theta from the downward vertical, + towards the direction of
//   travel; entry angle theta_f = acos(1 - z/r), exit angle theta_r,
//   maximum-stress angle theta_m = (c1 + c2 |i|) theta_f;
//   sigma(theta) = (k_c/b + k_phi) r^n (cos theta - cos theta_f)^n  on
//   [theta_m, theta_f], mirrored onto [theta_r, theta_m] (Wong-Reece);
//   j_x(theta) = r [(theta_f - theta) - (1 - i)(sin theta_f - sin theta)],
//   j_y(theta) = r (1 - i) tan(beta) (theta_f - theta);
//   tau = (c + sigma tan phi)(1 - exp(-j / K)), directed along (j_x, j_y)
//   (one Janosi-Hanamoto law for the combined shear displacement);
//   drawbar pull  F_x = r b Int (tau_x cos - sigma sin),
//   vertical load F_z = r b Int (sigma cos + tau_x sin),
//   lateral force F_y = r b Int tau_y,  resisting torque T = r^2 b Int tau_x.
// The integrals use Gauss-Legendre on each side of theta_m.
//
// Dynamics (what makes it a contact model rather than a formula):
// - Hunt-Crossley: the normal stresses are scaled by (1 + alpha dz/dt), so
//   the force is continuous at touch-down and lift-off (it vanishes with
//   the sinkage) and damps the wheel's bounce.
// - Plastic sinkage: soil pressed to a depth z_p stays there. Below z_p
//   the wheel meets compacted soil and unloads along a stiff elastic line;
//   z_p persists under a standing wheel and fades as the wheel moves onto
//   fresh soil (all of it virgin after one contact length). Updated once
//   per Compute (once per physics tick).
// - A standing wheel pressed into virgin soil is loaded on both sides of
//   the bottom (theta_r = -theta_f, the patch sheared alike); once it
//   rolls, the rear contact goes (theta_r -> 0) over half a contact length,
//   the distribution becomes Wong-Reece's and the rolling term of j_x grows
//   in as the patch fills with soil that entered it by rolling. Rocking
//   back and forth inside the rut moves continuously between the two, and
//   only travel past the rut meets fresh soil.
// - Slip ratio i and slip angle beta are relaxed states (the transient
//   slip of tyre models): d s/dt = (v_slip - V s) / L with V the larger of
//   the rolling and travel speeds and L the contact length. In steady state
//   s is the textbook slip; at rest it integrates the slip displacement, so
//   a parked wheel holds like a stiff spring up to the traction limit and
//   does not creep, and nothing divides by a vanishing speed.
//
//
// Off by default (SoilModelParams; the defaults give the model above):
// - Bulldozing (bulldozing = true): Bekker's resistance of the soil pushed
//   ahead of a sunk wheel, as Wong gives it (Theory of Ground Vehicles,
//   ch. 2, "bulldozing resistance", after Bekker 1960/1969), for a wheel of
//   width b sunk z into soil of cohesion c, friction angle phi, unit weight
//   gamma = rho g:
//     R_b = b (0.67 c z K_pc + 0.5 gamma z^2 K_pgamma),
//     K_pc = (N_c - tan phi) cos^2 phi,  K_pgamma = (2 N_gamma / tan phi + 1) cos^2 phi,
//   with the bearing-capacity factors N_q = exp(pi tan phi) tan^2(pi/4 + phi/2)
//   (Prandtl-Reissner), N_c = (N_q - 1) / tan phi, N_gamma = 2 (N_q + 1) tan phi
//   (Vesic 1973). It acts against the travel on the rim's front (a normal
//   stress on a rigid rim: through the centre, no torque), fades in with the
//   rolling (not on a standing wheel) and below low_speed_m_s.
// - Slip sinkage (slip_sinkage_n1 > 0): the sinkage exponent grows with the
//   slip, n = n0 + n1 |i| (Ding, Gao, Deng, Nagatani, Yoshida, J.
//   Terramechanics 48(1), 27-45, 2011), so a spinning wheel digs in deeper
//   than the shear's vertical term alone makes it.
// - Multi-pass (a terrain::DeformationLayer given to the contact): every
//   wheel writes the rut it leaves (depth below the undisturbed surface and
//   the largest normal stress it put on the soil) and reads the rut ahead of
//   it. Wong's repetitive-loading model (Theory of Ground Vehicles, ch. 2,
//   "response to repetitive loading"; Wong, Terramechanics and Off-Road
//   Vehicles, 1989): soil loaded to p_u at sinkage z_u reloads along a stiff
//   line p = p_u - k_u (z_u - z) and follows the virgin curve k z^n again
//   once that is exceeded; here sigma(z) = min(k z^n, max(0, p_u + k_u (z - z_u)))
//   with k_u = unloading_stiffness_ratio * k z_u^(n - 1) (the ratio over the
//   virgin secant), and the contact starts where that is positive. A rear
//   wheel in a front wheel's rut sinks a little further and meets far less
//   compaction resistance.
//
// Not modelled: bulldozing of the side walls in a turn, the rut's elastic
// rebound behind the wheel (the exit angle stays at the bottom).
#pragma once

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>

#include "selene/terrain/deformation_layer.h"
#include "selene/terrain/soil_map.h"
#include "selene/vehicle/wheel_contact.h"

namespace selene::vehicle {

struct SoilModelParams {
  // Wong-Reece maximum-stress angle theta_m = (c1 + c2 |i|) theta_f;
  // c1 ~ 0.4, c2 ~ 0.15 as identified by Wong and Reece and used by
  // Iagnemma and Ishigami for lunar-like sands.
  double c1 = 0.4, c2 = 0.15;
  double lateral_shear_modulus_ratio = 1.0;  // K_y / K
  double grouser_height_m = 0;  // > 0: shear acts at r + h (effective shear radius)
  double hunt_crossley_alpha_s_m = 1.5;  // s/m, normal damping per unit load
  // unloading stiffness over the loading stiffness dW/dz at z_p; Wong's
  // unloading-reloading tests give an order of magnitude
  double unloading_stiffness_ratio = 10;
  // a damper on the contact point's slip that fades out above
  // low_speed_m_s: damps the parked rover's sway on its shear springs
  double low_speed_damping_s_m = 2.0;  // s/m, times the normal load
  double low_speed_m_s = 0.05;
  int quadrature_points = 8;  // Gauss-Legendre points on each side of theta_m (2..16)
  // Bekker's bulldozing resistance (see above); gravity gives the soil's
  // unit weight rho g
  bool bulldozing = false;
  double gravity_m_s2 = 1.625;
  // Ding et al.'s slip sinkage: n = n0 + slip_sinkage_n1 |i| (0: off)
  double slip_sinkage_n1 = 0;
};

// The quasi-static stresses of one wheel at a given sinkage and slip.
struct SoilWheelState {
  double sinkage_m = 0;   // z below the undisturbed surface at the front
  double slip = 0;        // i: (r w - v) / (r w) driving, (r w - v) / v braking; in [-1, 1]
  double tan_slip_angle = 0;  // v_y / v_x
  // 1: standing wheel pressed in (symmetric contact, no rolling shear);
  // 0: rolling (Wong-Reece)
  double standing = 0;
  double stress_scale = 1;  // Hunt-Crossley and unloading factor on the stresses
  // the rut ahead (multi-pass): its depth below the undisturbed surface and
  // the largest normal stress the soil there has carried; 0: virgin soil
  double rut_depth_m = 0, rut_pressure_pa = 0;
  double bulldozing_scale = 1;  // on the bulldozing resistance (the contact's fade at low speed)
};

struct SoilWheelForces {
  double drawbar_pull = 0;  // N, + along the direction of travel
  double vertical = 0;      // N, + up (the load the soil carries)
  double lateral = 0;       // N, against the lateral slip
  double torque = 0;        // N m, resisting the wheel's rotation
  double entry_angle = 0, exit_angle = 0, max_stress_angle = 0;  // rad
  double bulldozing = 0;    // N, Bekker's bulldozing resistance (already in drawbar_pull)
  double max_pressure = 0;  // Pa, the largest normal stress on the rim
};

// Bekker's bulldozing resistance R_b (N) of a wheel of width b sunk z into
// the soil (the formula above, with gamma = rho g).
double BulldozingResistance(const terrain::SoilClass& soil, double width, double sinkage, double gravity);

// Throws selene::Error if the soil cannot carry a wheel of that width
// (k_c / b + k_phi <= 0) or the parameters are out of range.
void ValidateSoil(const terrain::SoilClass& soil, double wheel_width, const SoilModelParams& params);

SoilWheelForces SoilStresses(const terrain::SoilClass& soil, const SoilModelParams& params, double radius,
                             double width, const SoilWheelState& state);

// Sinkage of a rolling wheel (standing = 0) or a standing one (1) under a
// vertical load at the given slip, by bisection on SoilStresses.
double SoilSinkageForLoad(const terrain::SoilClass& soil, const SoilModelParams& params, double radius, double width,
                          double load_N, double slip, double standing);

// The reference soil sets shipped with the sources
// (terrain_cache/soils/reference_sets.json): lunar_classic, grc1, grc3,
// earth_dry_sand.
std::filesystem::path ReferenceSoilSets();

// The soil under a point; never null. The function must be cheap: it is
// called once per wheel and step.
using SoilFn = std::function<const terrain::SoilClass*(double x, double y)>;
// The soil of a map (which must outlive the function).
SoilFn MapSoil(const terrain::SoilMap* map);

class SoilWheelContact final : public WheelContact {
 public:
  // layer: the shared deformation layer every wheel writes its rut to and
  // reads the ruts ahead from (it must outlive the contact); null: every
  // wheel meets virgin soil.
  SoilWheelContact(GroundFn ground, SoilFn soil, const SoilModelParams& params,
                   terrain::DeformationLayer* layer = nullptr);
  void Compute(const WheelContactInput& in, WheelContactOutput* out) override;
  // soil is far softer than the rigid penalty spring (soil_contact_test)
  double ValidatedStep() const override { return 4e-3; }

  WheelContactHistory history() const override { return {slip_x_, slip_y_, z_plastic_, rolled_}; }
  void set_history(const WheelContactHistory& h) override {
    slip_x_ = h.slip_x;
    slip_y_ = h.slip_y;
    z_plastic_ = h.plastic_sinkage_m;
    rolled_ = h.rolled;
  }

  // Internal states, for telemetry and tests.
  double plastic_sinkage() const { return z_plastic_; }
  double standing() const { return 1 - std::abs(rolled_); }

 private:
  GroundFn ground_;
  SoilFn soil_;
  SoilModelParams p_;
  terrain::DeformationLayer* layer_ = nullptr;
  const terrain::SoilClass* validated_ = nullptr;  // the last soil checked against the wheel
  double validated_width_ = 0;
  double slip_x_ = 0, slip_y_ = 0;  // relaxed slip states
  double z_plastic_ = 0;            // plastic sinkage under the wheel
  double rolled_ = 0;  // half contact lengths rolled out of the rut, in [-1, 1] (0: standing pressed in)
};

// Soil contacts on one ground and soil, one per wheel (and one deformation
// layer, if given: multi-pass).
WheelContacts SoilContacts(int wheels, const GroundFn& ground, const SoilFn& soil, const SoilModelParams& params = {},
                           terrain::DeformationLayer* layer = nullptr);

}  // namespace selene::vehicle
