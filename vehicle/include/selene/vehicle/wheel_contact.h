// The wheel-ground interface: one narrow WheelContact per wheel. In: the
// wheel's pose and the velocity of its lowest point; out: the force the
// ground puts on the wheel at the contact point. The soil model (its own
// issue) implements the same interface; until then RigidWheelContact
// stands behind it -- a stiff, damped penalty contact with regularised
// Coulomb friction on a rigid surface, named as such.
// World frame: x east, y north, z up; SI units.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "selene/terrain/terrain_query.h"

namespace selene::vehicle {

struct WheelContactInput {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // wheel centre
  Eigen::Vector3d axle = Eigen::Vector3d::UnitY();   // unit spin axis
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();   // of the centre
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // of the wheel
  double radius = 0.4, width = 0.25;
  // For a stable explicit step: the mass the contact point moves with
  // (wheel mass plus spin inertia over r^2) and the step length. Friction
  // is capped so that it cannot reverse the sliding within one step.
  double effective_mass = 0;  // kg; 0: no cap
  double dt = 0;              // s
};

struct WheelContactOutput {
  bool in_contact = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // the contact point (lowest rim point)
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // on the wheel, acting at its centre...
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // ...with this torque about the centre
  double normal_force = 0;   // N
  double penetration = 0;    // m: into the rigid ground, or the soil model's sinkage
  double slip_speed = 0;     // m/s of the contact point over the ground
  double slip = 0;           // slip ratio (soil model; + driving, - braking)
  double slip_angle = 0;     // rad (soil model)
};

// What a contact remembers between steps (the soil model's relaxed slip,
// its rut and how far the wheel has rolled out of it): plain data, so that
// a rover's whole state can be copied and restored (RoverState).
struct WheelContactHistory {
  double slip_x = 0, slip_y = 0;  // relaxed slip states
  double plastic_sinkage_m = 0;   // the rut under the wheel
  double rolled = 0;              // half contact lengths rolled out of it, in [-1, 1]
};

class WheelContact {
 public:
  virtual ~WheelContact() = default;
  virtual void Compute(const WheelContactInput& in, WheelContactOutput* out) = 0;
  // The contact's memory; a memoryless contact has none.
  virtual WheelContactHistory history() const { return {}; }
  virtual void set_history(const WheelContactHistory&) {}
  // The largest physics step (s) at which the rover with this contact
  // passes its step-halving check (end position and energy of a 100 m
  // drive over rough terrain within 1 %).
  virtual double ValidatedStep() const = 0;
};

// The ground as the contact sees it: height and upward unit normal at
// (x, y); false where there is no data.
using GroundFn = std::function<bool(double x, double y, double* z, Eigen::Vector3d* normal)>;

struct RigidContactParams {
  double stiffness = 2e5;       // N/m
  double damping = 3e3;         // N s/m
  double friction = 0.8;        // Coulomb coefficient
  double slip_regularization = 0.01;  // m/s: friction ramps up over this sliding speed
};

class RigidWheelContact final : public WheelContact {
 public:
  RigidWheelContact(GroundFn ground, const RigidContactParams& params) : ground_(std::move(ground)), p_(params) {}
  void Compute(const WheelContactInput& in, WheelContactOutput* out) override;
  // the stiff penalty spring needs a short step (multibody_rover_test)
  double ValidatedStep() const override { return 5e-4; }

 private:
  GroundFn ground_;
  RigidContactParams p_;
};

// The ground of a terrain cache (height and normal at level 0; no data over
// holes and outside), or flat ground at z = 0 when terrain is null. The
// query must outlive the function.
GroundFn TerrainGround(terrain::TerrainQuery* terrain);

// A plane through the origin rising along +x at the grade (rad; 0: flat
// ground at z = 0), for test rigs, benchmarks and gradeability runs.
GroundFn InclinedPlane(double grade_rad);

using WheelContacts = std::vector<std::unique_ptr<WheelContact>>;

// Rigid contacts on one ground, one per wheel.
WheelContacts RigidContacts(int wheels, const GroundFn& ground, const RigidContactParams& params = {});

}  // namespace selene::vehicle
