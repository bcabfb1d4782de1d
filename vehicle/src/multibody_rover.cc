#include "selene/vehicle/multibody_rover.h"

#include <BulletCollision/CollisionShapes/btHeightfieldTerrainShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include <Eigen/Geometry>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

constexpr int kPerWheel = 3;  // suspension, steer, spin
constexpr double kBumpTravel = 0.15;  // m of wheel travel beyond the ride-height range, each way
constexpr double kStopStiffness = 2e6;
// Wheel-speed PI on top of the back-EMF feed-forward (V per rad/s and per
// rad); the back EMF itself already damps the wheel strongly.
constexpr double kSpeedKp = 2.0, kSpeedKi = 20.0;

Eigen::Vector3d E(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btVector3 B(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// collision groups: the body meets terrain and rocks, the wheels only rocks
constexpr int kGroupBody = 1, kGroupWheel = 2, kGroupTerrain = 4, kGroupRock = 8;

// A half-ellipsoid dome of footprint diameter d and height h as a convex
// hull: rings at 0, 30 and 60 degrees of elevation and the top, its base a
// little below the ground so that it sits on slopes without a gap.
std::unique_ptr<btConvexHullShape> DomeShape(double d, double h) {
  auto shape = std::make_unique<btConvexHullShape>();
  const double sink = 0.1 * h;
  for (const double elev : {0.0, std::numbers::pi / 6, std::numbers::pi / 3}) {
    for (int k = 0; k < 12; ++k) {
      const double az = 2 * std::numbers::pi * k / 12;
      shape->addPoint(btVector3(0.5 * d * std::cos(elev) * std::cos(az), 0.5 * d * std::cos(elev) * std::sin(az),
                                h * std::sin(elev)),
                      false);
      if (elev == 0.0) shape->addPoint(btVector3(0.5 * d * std::cos(az), 0.5 * d * std::sin(az), -sink), false);
    }
  }
  shape->addPoint(btVector3(0, 0, h), true);
  return shape;
}

// Terrain and rocks never move: static and asleep, so that the world does
// not recompute their bounds every step (with setForceUpdateAllAabbs off).
void MakeStatic(btCollisionObject* o) {
  o->setCollisionFlags(o->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  o->setActivationState(ISLAND_SLEEPING);
}

// The body collision window's posts lie on the world lattice of multiples
// of its spacing (MoveWindow), and btHeightfieldTerrainShape (quad edges
// not flipped) splits each cell along its (i + 1, j) - (i, j + 1)
// diagonal: the window's surface at (x, y). False where a post has no data.
bool WindowHeight(const GroundFn& ground, double spacing, double x, double y, double* z) {
  const double gx = x / spacing, gy = y / spacing;
  const double i = std::floor(gx), j = std::floor(gy), a = gx - i, b = gy - j;
  double z00 = 0, z10 = 0, z01 = 0, z11 = 0;
  Eigen::Vector3d n;
  if (!ground(i * spacing, j * spacing, &z00, &n) || !ground((i + 1) * spacing, j * spacing, &z10, &n) ||
      !ground(i * spacing, (j + 1) * spacing, &z01, &n) || !ground((i + 1) * spacing, (j + 1) * spacing, &z11, &n))
    return false;
  *z = a + b <= 1 ? z00 + a * (z10 - z00) + b * (z01 - z00) : z11 + (1 - a) * (z01 - z11) + (1 - b) * (z10 - z11);
  return true;
}

// A start placed on the ground stands this far above it, against rounding.
constexpr double kStartClearance = 1e-3;

}  // namespace

struct MultibodyRover::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::unique_ptr<btMultiBody> body;
  std::array<std::unique_ptr<WheelContact>, 6> contacts;
  std::array<double, 6> wx{}, wy{};
  std::array<double, 6> speed_integral{};
  double preload = 0;
  double travel = 0;  // bump stops at +-travel of joint position
  double contact_mass = 0;  // wheel mass plus spin inertia over r^2
  btAlignedObjectArray<btVector3> omega, vel;
  MultibodyRoverOptions opt;
  ImuState imu;
  std::array<EncoderState, 6> encoders{};
  std::array<double, 6> wheel_angle{};
  // body collisions
  std::unique_ptr<btCompoundShape> body_shape;
  std::unique_ptr<btBoxShape> body_box;
  std::unique_ptr<btMultiBodyLinkCollider> body_collider;
  std::unique_ptr<btCylinderShape> wheel_shape;
  std::array<std::unique_ptr<btMultiBodyLinkCollider>, 6> wheel_colliders;
  std::vector<double> window_heights;
  std::unique_ptr<btHeightfieldTerrainShape> window_shape;
  std::unique_ptr<btCollisionObject> window_object;
  double window_x = 0, window_y = 0;
  double rocks_x = 1e300, rocks_y = 1e300;  // where the rock set was last updated
  struct ActiveRock {
    std::unique_ptr<btConvexHullShape> shape;
    std::unique_ptr<btCollisionObject> object;
  };
  std::unordered_map<size_t, ActiveRock> rocks;

  void MoveWindow(double x, double y);
  void UpdateRocks(double x, double y);
};

void MultibodyRover::Impl::MoveWindow(double x, double y) {
  const BodyCollision& c = opt.collision;
  const int n = static_cast<int>(std::lround(c.window_m / c.spacing_m)) + 1;
  const double half = 0.5 * (n - 1) * c.spacing_m;
  // the posts on one world lattice (multiples of the spacing) wherever the
  // window is centred: every window samples the same points, so that a
  // re-centring leaves the surface under the body as it was (sampled in
  // between, a bump shifts and changes height under a body resting on it)
  const double i0 = std::round((x - half) / c.spacing_m), j0 = std::round((y - half) / c.spacing_m);
  const double cx = i0 * c.spacing_m + half, cy = j0 * c.spacing_m + half;
  window_heights.assign(static_cast<size_t>(n) * n, 0.0);
  std::vector<char> valid(window_heights.size(), 0);
  double lo = 1e300, hi = -1e300;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      double z = 0;
      Eigen::Vector3d normal;
      const size_t k = static_cast<size_t>(j) * n + i;
      if (c.ground((i0 + i) * c.spacing_m, (j0 + j) * c.spacing_m, &z, &normal)) {
        window_heights[k] = z;
        valid[k] = 1;
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    }
  }
  if (lo > hi) lo = hi = 0;  // no data at all: a flat sheet far below nothing
  // posts without data: as low as the lowest, so that they never lift the body
  for (size_t k = 0; k < valid.size(); ++k)
    if (!valid[k]) window_heights[k] = lo;
  if (window_object) world.removeCollisionObject(window_object.get());
  window_shape = std::make_unique<btHeightfieldTerrainShape>(n, n, window_heights.data(), lo, hi, 2, false);
  window_shape->setLocalScaling(btVector3(c.spacing_m, c.spacing_m, 1));
  window_object = std::make_unique<btCollisionObject>();
  window_object->setCollisionShape(window_shape.get());
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(cx, cy, 0.5 * (lo + hi)));  // Bullet centres the heightfield on its bounds
  window_object->setWorldTransform(t);
  window_object->setFriction(c.friction);
  MakeStatic(window_object.get());
  world.addCollisionObject(window_object.get(), kGroupTerrain, kGroupBody);
  window_x = cx;
  window_y = cy;
}

void MultibodyRover::Impl::UpdateRocks(double x, double y) {
  const BodyCollision& c = opt.collision;
  const double r2 = c.rock_radius_m * c.rock_radius_m;
  for (auto it = rocks.begin(); it != rocks.end();) {
    const terrain::Rock& k = c.rocks[it->first];
    if ((k.x - x) * (k.x - x) + (k.y - y) * (k.y - y) > 1.2 * 1.2 * r2) {
      world.removeCollisionObject(it->second.object.get());
      it = rocks.erase(it);
    } else {
      ++it;
    }
  }
  for (size_t i = 0; i < c.rocks.size(); ++i) {
    const terrain::Rock& k = c.rocks[i];
    if ((k.x - x) * (k.x - x) + (k.y - y) * (k.y - y) > r2 || rocks.count(i)) continue;
    double z = 0;
    Eigen::Vector3d normal;
    if (!c.ground(k.x, k.y, &z, &normal)) continue;
    ActiveRock a;
    a.shape = DomeShape(k.diameter, k.height);
    a.object = std::make_unique<btCollisionObject>();
    a.object->setCollisionShape(a.shape.get());
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(k.x, k.y, z));
    a.object->setWorldTransform(t);
    a.object->setFriction(c.friction);
    MakeStatic(a.object.get());
    world.addCollisionObject(a.object.get(), kGroupRock, kGroupBody | kGroupWheel);
    rocks.emplace(i, std::move(a));
  }
  rocks_x = x;
  rocks_y = y;
}

MultibodyRover::MultibodyRover(const VehicleDescription& v, const MultibodyRoverOptions& o,
                               std::array<std::unique_ptr<WheelContact>, 6> contacts)
    : impl_(std::make_unique<Impl>()), vehicle_(v) {
  SELENE_THROW_UNLESS(o.step_s >= 0 && o.step_s <= 0.01, "multibody step {} s must lie in (0, 0.01] (0: the "
                      "contacts' validated step)", o.step_s);
  SELENE_THROW_UNLESS(std::abs(o.start_pitch) < 1.2, "start pitch {} rad must lie within +-1.2", o.start_pitch);
  SELENE_THROW_UNLESS(std::abs(o.start_roll) < 1.2, "start roll {} rad must lie within +-1.2", o.start_roll);
  SELENE_THROW_UNLESS(o.gravity > 0 && o.gravity < 30, "gravity {} m/s^2 must lie in (0, 30)", o.gravity);
  for (const auto& c : contacts) SELENE_THROW_UNLESS(c != nullptr, "every wheel needs a WheelContact");
  Impl& m = *impl_;
  m.opt = o;
  if (m.opt.step_s == 0) {
    m.opt.step_s = contacts[0]->ValidatedStep();
    for (const auto& c : contacts) m.opt.step_s = std::min(m.opt.step_s, c->ValidatedStep());
  }
  m.contacts = std::move(contacts);
  const double r = v.wheel_radius_m, h = v.cg_height_m;
  const double xs[3] = {0.5 * v.wheelbase_m, 0.0, -0.5 * v.wheelbase_m};
  for (int k = 0; k < 6; ++k) {
    m.wx[k] = xs[k / 2];
    m.wy[k] = (k % 2 == 0 ? 0.5 : -0.5) * v.track_m;
  }
  const double base_mass = v.chassis_mass_kg + v.cabin_mass_kg;
  // a wheel's mass split over its three links: upright, hub, wheel
  const double m_up = 0.2 * v.wheel_mass_kg, m_hub = 0.2 * v.wheel_mass_kg, m_wheel = 0.6 * v.wheel_mass_kg;
  const double rotor = v.drive_motor.rotor_inertia * v.drive_motor.gear_ratio * v.drive_motor.gear_ratio;
  const btVector3 small_inertia(0.01, 0.01, 0.01);
  const btVector3 wheel_inertia(m_wheel * (3 * r * r + v.wheel_width_m * v.wheel_width_m) / 12,
                                0.5 * m_wheel * r * r + rotor,
                                m_wheel * (3 * r * r + v.wheel_width_m * v.wheel_width_m) / 12);
  m.body = std::make_unique<btMultiBody>(6 * kPerWheel, base_mass, btVector3(v.inertia_xx, v.inertia_yy, v.inertia_zz),
                                         false, false);
  for (int k = 0; k < 6; ++k) {
    const int s = k * kPerWheel;
    m.body->setupPrismatic(s, m_up, small_inertia, -1, btQuaternion::getIdentity(), btVector3(0, 0, 1),
                           btVector3(m.wx[k], m.wy[k], r - h), btVector3(0, 0, 0), true);
    m.body->setupRevolute(s + 1, m_hub, small_inertia, s, btQuaternion::getIdentity(), btVector3(0, 0, 1),
                          btVector3(0, 0, 0), btVector3(0, 0, 0), true);
    m.body->setupRevolute(s + 2, m_wheel, wheel_inertia, s + 1, btQuaternion::getIdentity(), btVector3(0, 1, 0),
                          btVector3(0, 0, 0), btVector3(0, 0, 0), true);
  }
  m.body->finalizeMultiDof();
  m.contact_mass = m_wheel + wheel_inertia.y() / (r * r);
  m.body->setLinearDamping(0);
  m.body->setAngularDamping(0);
  m.body->setCanSleep(false);
  m.body->setHasSelfCollision(false);
  // base orientation Rz(yaw) Ry(-pitch) Rx(roll); Bullet keeps its inverse
  const btQuaternion world_to_base = btQuaternion(btVector3(1, 0, 0), -o.start_roll) *
                                     btQuaternion(btVector3(0, 1, 0), o.start_pitch) *
                                     btQuaternion(btVector3(0, 0, 1), -o.start_yaw);
  m.body->setWorldToBaseRot(world_to_base);
  m.body->setBasePos(B(o.start) + quatRotate(world_to_base.inverse(), btVector3(0, 0, h)));
  m.world.setGravity(btVector3(0, 0, -o.gravity));
  m.world.setForceUpdateAllAabbs(false);
  m.world.getSolverInfo().m_numIterations = 5;  // contacts with rocks and terrain only; the joints are exact
  m.world.addMultiBody(m.body.get());
  if (o.collision.ground) {
    const BodyCollision& c = o.collision;
    SELENE_THROW_UNLESS(c.window_m >= 4 * c.spacing_m && c.spacing_m > 0 && c.window_m / c.spacing_m <= 1024,
                        "collision window {} m at {} m spacing: expected 4 to 1024 posts a side", c.window_m,
                        c.spacing_m);
    SELENE_THROW_UNLESS(c.rock_radius_m > 0 && c.friction >= 0, "collision: rock radius and friction must be >= 0");
    SELENE_THROW_UNLESS(c.contact_stiffness_N_m > 0 && c.contact_damping_N_s_m >= 0,
                        "collision: contact stiffness {} N/m must be > 0 and damping {} N s/m >= 0",
                        c.contact_stiffness_N_m, c.contact_damping_N_s_m);
    for (const terrain::Rock& k : c.rocks)
      SELENE_THROW_UNLESS(k.diameter > 0 && k.height > 0, "collision: a rock at ({}, {}) has no size", k.x, k.y);
    // the body box, its centre above the centre of mass by what the
    // clearance and the box height put there
    m.body_box = std::make_unique<btBoxShape>(
        btVector3(0.5 * v.body_length_m, 0.5 * v.body_width_m, 0.5 * v.body_height_m));
    m.body_shape = std::make_unique<btCompoundShape>();
    btTransform offset;
    offset.setIdentity();
    offset.setOrigin(btVector3(0, 0, v.belly_clearance_m + 0.5 * v.body_height_m - h));
    m.body_shape->addChildShape(offset, m.body_box.get());
    m.body_collider = std::make_unique<btMultiBodyLinkCollider>(m.body.get(), -1);
    m.body_collider->setCollisionShape(m.body_shape.get());
    m.body_collider->setFriction(c.friction);
    m.body_collider->setContactStiffnessAndDamping(c.contact_stiffness_N_m, c.contact_damping_N_s_m);
    m.world.addCollisionObject(m.body_collider.get(), kGroupBody, kGroupTerrain | kGroupRock);
    m.body->setBaseCollider(m.body_collider.get());
    m.wheel_shape = std::make_unique<btCylinderShape>(btVector3(r, 0.5 * v.wheel_width_m, r));  // along y
    for (int k = 0; k < 6; ++k) {
      auto& w = m.wheel_colliders[k];
      w = std::make_unique<btMultiBodyLinkCollider>(m.body.get(), k * kPerWheel + 2);
      w->setCollisionShape(m.wheel_shape.get());
      w->setFriction(c.friction);
      w->setContactStiffnessAndDamping(c.contact_stiffness_N_m, c.contact_damping_N_s_m);
      m.world.addCollisionObject(w.get(), kGroupWheel, kGroupRock);
      m.body->getLink(k * kPerWheel + 2).m_collider = w.get();
    }
    btAlignedObjectArray<btQuaternion> rot;
    btAlignedObjectArray<btVector3> pos;
    m.body->forwardKinematics(rot, pos);
    m.body->updateCollisionObjectWorldTransforms(rot, pos);
    m.MoveWindow(o.start.x(), o.start.y());
    m.UpdateRocks(o.start.x(), o.start.y());
  }
  // each spring carries a sixth of the chassis at nominal ride height
  m.preload = base_mass * o.gravity / 6.0;
  m.travel = std::max(v.ride_height_max_m - v.ride_height_nominal_m, v.ride_height_nominal_m - v.ride_height_min_m) +
             kBumpTravel;
  m.imu = InitialImuState(o.imu);
  m.omega.resize(6 * kPerWheel + 1);
  m.vel.resize(6 * kPerWheel + 1);
  state_.position = E(m.body->getBasePos());
}

MultibodyRover::~MultibodyRover() {
  Impl& m = *impl_;
  for (auto& [i, rock] : m.rocks) m.world.removeCollisionObject(rock.object.get());
  if (m.window_object) m.world.removeCollisionObject(m.window_object.get());
  for (auto& w : m.wheel_colliders)
    if (w) m.world.removeCollisionObject(w.get());
  if (m.body_collider) m.world.removeCollisionObject(m.body_collider.get());
  m.world.removeMultiBody(m.body.get());
}

double MultibodyRover::step_s() const { return impl_->opt.step_s; }

std::array<double, 6> MultibodyRover::wheel_x() const { return impl_->wx; }
std::array<double, 6> MultibodyRover::wheel_y() const { return impl_->wy; }

void MultibodyRover::Step(const RoverCommand& cmd) {
  Impl& m = *impl_;
  btMultiBody& b = *m.body;
  const VehicleDescription& v = vehicle_;
  const double dt = m.opt.step_s;
  const double ride = cmd.ride_height < 0 ? v.ride_height_nominal_m
                                          : std::clamp(cmd.ride_height, v.ride_height_min_m, v.ride_height_max_m);
  const double q0 = -(ride - v.ride_height_nominal_m);  // wheel position along body z for that ride height
  b.compTreeLinkVelocities(&m.omega[0], &m.vel[0]);
  const DcMotorParams& mot = v.drive_motor;
  std::array<double, 6> drive_torque{}, gear_power{}, speed_before{};
  for (int k = 0; k < 6; ++k) speed_before[k] = b.getJointVel(k * kPerWheel + 2);
  for (int k = 0; k < 6; ++k) {
    const int s = k * kPerWheel;
    // suspension: preload, spring about the ride height, damper, bump stops
    const double q = b.getJointPos(s), qd = b.getJointVel(s);
    double f = -m.preload - v.spring_stiffness_N_m * v.spring_mount_fraction * (q - q0) - v.damping_N_s_m * qd;
    if (q > m.travel) f -= kStopStiffness * (q - m.travel);
    if (q < -m.travel) f -= kStopStiffness * (q + m.travel);
    b.addJointTorque(s, f);
    // steer servo
    const double steer = std::clamp(cmd.steer[k], -v.max_steer_rad, v.max_steer_rad);
    b.addJointTorque(s + 1, m.opt.steer_stiffness * (steer - b.getJointPos(s + 1)) -
                                m.opt.steer_damping * b.getJointVel(s + 1));
    // drive: a PI speed loop sets the voltage; the DC motor (quasi-static
    // electrically, rigidly geared) gives current and torque
    const double w = b.getJointVel(s + 2), wt = cmd.wheel_speed[k];
    const double err = wt - w;
    m.speed_integral[k] = std::clamp(m.speed_integral[k] + err * dt, -5.0, 5.0);
    const double motor_w = w * mot.gear_ratio;
    double volt = mot.back_emf_constant * wt * mot.gear_ratio + kSpeedKp * err + kSpeedKi * m.speed_integral[k];
    volt = std::clamp(volt, -mot.max_voltage, mot.max_voltage);
    double amp = std::clamp((volt - mot.back_emf_constant * motor_w) / mot.resistance_ohm, -mot.max_current,
                            mot.max_current);
    volt = mot.resistance_ohm * amp + mot.back_emf_constant * motor_w;  // what the limit leaves
    const double tau_m = mot.torque_constant * amp - mot.damping * motor_w;
    const bool driving = tau_m * w >= 0;
    const double tau_joint = tau_m * mot.gear_ratio * (driving ? mot.gear_efficiency : 1.0 / mot.gear_efficiency);
    b.addJointTorque(s + 2, tau_joint);
    drive_torque[k] = tau_joint;
    state_.copper_loss_J += amp * amp * mot.resistance_ohm * dt;
    state_.motor_damping_loss_J += mot.damping * motor_w * motor_w * dt;
    gear_power[k] = tau_m * motor_w - tau_joint * w;  // the gearbox's loss (motor side minus wheel side)
    state_.motor_current[k] = amp;
    state_.motor_voltage[k] = volt;
    state_.electrical_energy_J += volt * amp * dt;
    // ground contact on the wheel
    WheelContactInput in;
    in.center = E(b.localPosToWorld(s + 2, btVector3(0, 0, 0)));
    in.axle = E(b.localDirToWorld(s + 2, btVector3(0, 1, 0))).normalized();
    in.linear_velocity = E(b.localDirToWorld(s + 2, m.vel[s + 3]));
    in.angular_velocity = E(b.localDirToWorld(s + 2, m.omega[s + 3]));
    in.radius = v.wheel_radius_m;
    in.width = v.wheel_width_m;
    in.effective_mass = m.contact_mass;
    in.dt = dt;
    WheelContactOutput out;
    m.contacts[k]->Compute(in, &out);
    state_.normal_force[k] = out.normal_force;
    state_.sinkage[k] = out.penetration;
    state_.slip[k] = out.slip;
    state_.slip_angle[k] = out.slip_angle;
    state_.ground_torque[k] = out.torque.dot(in.axle);
    if (out.in_contact) {
      b.addLinkForce(s + 2, B(out.force));
      b.addLinkTorque(s + 2, B(out.torque));
    }
  }
  const Eigen::Vector3d velocity_before = E(b.getBaseVel());
  if (m.body_collider) {
    const btVector3 p = b.getBasePos();
    if (std::max(std::abs(p.x() - m.window_x), std::abs(p.y() - m.window_y)) > 0.25 * m.opt.collision.window_m) {
      m.MoveWindow(p.x(), p.y());
      ++state_.collision_window_moves;
    }
    if (std::hypot(p.x() - m.rocks_x, p.y() - m.rocks_y) > 0.1 * m.opt.collision.rock_radius_m) m.UpdateRocks(p.x(), p.y());
  }
  m.world.stepSimulation(dt, 0, dt);
  if (m.body_collider) {
    // what the collisions did over the step: impulses over the step length
    state_.body_contact_force = 0;
    state_.rock_contacts = 0;
    state_.active_rocks = static_cast<int>(m.rocks.size());
    btDispatcher* d = m.world.getDispatcher();
    for (int i = 0; i < d->getNumManifolds(); ++i) {
      const btPersistentManifold* mf = d->getManifoldByIndexInternal(i);
      const bool body = mf->getBody0() == m.body_collider.get() || mf->getBody1() == m.body_collider.get();
      const bool rock = mf->getBody0()->getBroadphaseHandle()->m_collisionFilterGroup == kGroupRock ||
                        mf->getBody1()->getBroadphaseHandle()->m_collisionFilterGroup == kGroupRock;
      for (int c = 0; c < mf->getNumContacts(); ++c) {
        const btManifoldPoint& pt = mf->getContactPoint(c);
        if (pt.getDistance() > 0.01) continue;
        if (body) state_.body_contact_force += pt.getAppliedImpulse() / dt;
        if (rock) ++state_.rock_contacts;
      }
    }
  }

  state_.time_s += dt;
  state_.position = E(b.getBasePos());
  state_.velocity = E(b.getBaseVel());
  state_.angular_velocity = E(b.getBaseOmega());
  const btQuaternion base_to_world = b.getWorldToBaseRot().inverse();
  btMatrix3x3(base_to_world).getEulerYPR(state_.yaw, state_.pitch, state_.roll);
  // IMU: angular rate and specific force (acceleration minus gravity) in
  // body axes
  {
    const btQuaternion world_to_base = b.getWorldToBaseRot();
    const Eigen::Vector3d accel = (state_.velocity - velocity_before) / dt - Eigen::Vector3d(0, 0, -m.opt.gravity);
    const Eigen::Vector3d a_body = E(quatRotate(world_to_base, B(accel)));
    const Eigen::Vector3d w_body = E(quatRotate(world_to_base, B(state_.angular_velocity)));
    ImuOutput imu;
    StepImu(m.opt.imu, {w_body.x(), w_body.y(), w_body.z()}, {a_body.x(), a_body.y(), a_body.z()}, dt, &m.imu, &imu);
    if (imu.sampled) {
      state_.imu_gyro = imu.gyro;
      state_.imu_accel = imu.accel;
      ++state_.imu_samples;
    }
  }
  for (int k = 0; k < 6; ++k) {
    // joint work over the step with the mean joint speed (the torque is held)
    const double w_mean = 0.5 * (speed_before[k] + b.getJointVel(k * kPerWheel + 2));
    state_.wheel_work_J += drive_torque[k] * w_mean * dt;
    state_.gear_loss_J += gear_power[k] * dt;
    state_.suspension[k] = b.getJointPos(k * kPerWheel);
    state_.steer[k] = b.getJointPos(k * kPerWheel + 1);
    state_.wheel_speed[k] = b.getJointVel(k * kPerWheel + 2);
    m.wheel_angle[k] = b.getJointPos(k * kPerWheel + 2);
    state_.wheel_angle[k] = m.wheel_angle[k];
    EncoderOutput enc;
    StepEncoder(m.opt.encoder, m.wheel_angle[k], dt, &m.encoders[k], &enc);
    state_.encoder_count[k] = enc.count;
    state_.encoder_speed[k] = enc.speed;
  }
}

void PlaceOnGround(const VehicleDescription& v, const GroundFn& wheels, double x, double y, double yaw,
                   MultibodyRoverOptions* o) {
  SELENE_THROW_UNLESS(wheels != nullptr, "placing the rover needs a ground");
  const double r = v.wheel_radius_m;
  const double xs[3] = {0.5 * v.wheelbase_m, 0.0, -0.5 * v.wheelbase_m};
  std::array<double, 6> u{}, w{};
  for (int k = 0; k < 6; ++k) {
    u[k] = xs[k / 2];
    w[k] = (k % 2 == 0 ? 0.5 : -0.5) * v.track_m;
  }
  const auto ground_at = [&](double px, double py, double* z, Eigen::Vector3d* n) {
    SELENE_THROW_UNLESS(wheels(px, py, z, n), "no ground under the rover's wheels at ({:.2f}, {:.2f}) to start on",
                        px, py);
  };
  // the plane through the ground under the wheels, by least squares in the
  // heading's axes; the layout is symmetric about both, so the height,
  // the slope along and the slope across decouple
  const Eigen::Vector3d f(std::cos(yaw), std::sin(yaw), 0), l(-std::sin(yaw), std::cos(yaw), 0);
  double mean = 0, suz = 0, suu = 0, swz = 0, sww = 0;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(x, y, 0) + u[k] * f + w[k] * l;
    double z = 0;
    Eigen::Vector3d n;
    ground_at(p.x(), p.y(), &z, &n);
    mean += z / 6;
    suz += u[k] * z;
    suu += u[k] * u[k];
    swz += w[k] * z;
    sww += w[k] * w[k];
  }
  const double pitch = std::atan(suz / suu);
  const double roll = std::atan(swz / sww * std::cos(pitch));  // the chassis y axis in that plane
  SELENE_THROW_UNLESS(std::abs(pitch) < 1.2 && std::abs(roll) < 1.2,
                      "the ground at ({:.2f}, {:.2f}) is too steep to start on: pitch {:.2f}, roll {:.2f} rad", x, y,
                      pitch, roll);
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  const Eigen::Vector3d start(x, y, mean);
  // the least lift that clears everything: each wheel by the contacts'
  // own measure (the rim point towards the ground at the wheel centre,
  // against the plane there); a lift moves the rim by dz and its gap by
  // dz n_z
  double lift = -1e300;
  const Eigen::Vector3d axle = rot * Eigen::Vector3d::UnitY();
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d c = start + rot * Eigen::Vector3d(u[k], w[k], r);
    double z = 0;
    Eigen::Vector3d n;
    ground_at(c.x(), c.y(), &z, &n);
    Eigen::Vector3d down = -(n - n.dot(axle) * axle);
    if (down.norm() < 1e-9 || n.z() <= 1e-9) continue;  // no rim point towards that ground
    down.normalize();
    const double gap = (c + r * down - Eigen::Vector3d(c.x(), c.y(), z)).dot(n);
    lift = std::max(lift, -gap / n.z());
  }
  // the body box's bottom face above the collision window's surface, which
  // is piecewise planar: the face clears it where it clears the window's
  // posts under the face and the face's corners and edges where they cross
  // the window's cell edges and diagonals
  if (o->collision.ground) {
    const double s = o->collision.spacing_m;
    const double hl = 0.5 * v.body_length_m, hw = 0.5 * v.body_width_m;
    const Eigen::Vector3d fu = rot.col(0), fw = rot.col(1);
    const Eigen::Vector3d face = start + rot * Eigen::Vector3d(0, 0, v.belly_clearance_m);  // its centre
    const auto clear = [&](const Eigen::Vector3d& p) {  // a point on the face
      double z = 0;
      if (WindowHeight(o->collision.ground, s, p.x(), p.y(), &z)) lift = std::max(lift, z + kStartClearance - p.z());
    };
    // posts under the face: (u, w) on the face from the post's (x, y)
    Eigen::Matrix2d to_face;
    to_face << fu.x(), fw.x(), fu.y(), fw.y();
    to_face = to_face.inverse().eval();
    const double rx = hl * std::abs(fu.x()) + hw * std::abs(fw.x()), ry = hl * std::abs(fu.y()) + hw * std::abs(fw.y());
    for (double i = std::ceil((face.x() - rx) / s); i * s <= face.x() + rx; ++i) {
      for (double j = std::ceil((face.y() - ry) / s); j * s <= face.y() + ry; ++j) {
        const Eigen::Vector2d uw = to_face * Eigen::Vector2d(i * s - face.x(), j * s - face.y());
        if (std::abs(uw.x()) <= hl && std::abs(uw.y()) <= hw) clear(face + uw.x() * fu + uw.y() * fw);
      }
    }
    // the edges, at their ends and where they cross a cell edge (x / s or
    // y / s an integer) or a cell diagonal ((x + y) / s an integer)
    const Eigen::Vector3d corners[4] = {face + hl * fu + hw * fw, face - hl * fu + hw * fw, face - hl * fu - hw * fw,
                                        face + hl * fu - hw * fw};
    for (int e = 0; e < 4; ++e) {
      const Eigen::Vector3d a = corners[e], d = corners[(e + 1) % 4] - a;
      clear(a);
      const auto crossings = [&](double from, double span) {  // of from + t span with the multiples of s
        if (std::abs(span) < 1e-12) return;
        const double lo = std::min(from, from + span) / s, hi = std::max(from, from + span) / s;
        for (double k = std::ceil(lo); k <= hi; ++k) clear(a + ((k * s - from) / span) * d);
      };
      crossings(a.x(), d.x());
      crossings(a.y(), d.y());
      crossings(a.x() + a.y(), d.x() + d.y());
    }
  }
  if (lift < -1e299) lift = 0;
  o->start = start + Eigen::Vector3d(0, 0, lift);
  o->start_yaw = yaw;
  o->start_pitch = pitch;
  o->start_roll = roll;
}

VelocityControllerParams ControllerParamsFor(const MultibodyRover& rover) {
  const VehicleDescription& v = rover.vehicle();
  VelocityControllerParams p;
  p.wheel_x = rover.wheel_x();
  p.wheel_y = rover.wheel_y();
  p.wheel_radius = v.wheel_radius_m;
  p.max_steer = v.max_steer_rad;
  p.max_steer_rate = v.max_steer_rate_rad_s;
  p.max_speed = v.max_speed_m_s;
  p.max_yaw_rate = v.max_yaw_rate_rad_s;
  p.max_accel = v.max_accel_m_s2;
  p.max_jerk = v.max_jerk_m_s3;
  return p;
}

}  // namespace selene::vehicle
