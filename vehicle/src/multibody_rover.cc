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
#include "selene/vehicle/steering.h"
#include "selene/vehicle/suspension.h"

namespace selene::vehicle {
namespace {

constexpr double kBumpTravel = 0.15;  // m of wheel travel beyond the ride-height range, each way
constexpr double kStopStiffness = 2e6;
// The rocker-bogie's differential as a penalty constraint: its mode (the
// body pitching against the mean of the rockers) at about this frequency,
// lowered to keep the explicit step stable (omega dt <= 0.3), at 0.7 of
// critical damping; its stops on the rockers' and bogies' travel stiffer.
constexpr double kDifferentialHz = 20, kDifferentialOmegaDt = 0.3, kDifferentialDampingRatio = 0.7;
// The pivots' viscous friction: a tenth of the bogie's inertia over the
// step, which takes a tenth off a motion that alternates step by step and
// leaves slow ones (a few N m at a tenth of a radian a second on the
// seed-001 rover) alone.
constexpr double kPivotDampingPerStep = 0.1;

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
  WheelContacts contacts;
  int wheels = 0;
  PerWheel<double> wx{}, wy{};
  // the links of each wheel (-1: none), and the rocker-bogie's
  struct WheelLinks {
    int suspension = -1, steer = -1, spin = -1;
  };
  PerWheel<WheelLinks> links{};
  std::array<int, 2> rocker_link{-1, -1}, bogie_link{-1, -1};
  int link_count = 0;
  // the templates' parameters
  DoubleWishboneParams wishbone;
  RockerBogieParams rocker_bogie;
  SteeringParams steering;
  DriveParams drive;
  PerWheel<double> contact_mass{};  // wheel mass plus spin inertia over r^2
  btAlignedObjectArray<btVector3> omega, vel;
  MultibodyRoverOptions opt;
  // body collisions
  std::unique_ptr<btCompoundShape> body_shape;
  std::unique_ptr<btBoxShape> body_box;
  std::unique_ptr<btMultiBodyLinkCollider> body_collider;
  std::unique_ptr<btCylinderShape> wheel_shape;
  PerWheel<std::unique_ptr<btMultiBodyLinkCollider>> wheel_colliders;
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

  // the subsystems of a step, each from the multibody's joints through its
  // template's Step to joint torques
  void ApplySuspension(const VehicleDescription& v, const RoverCommand& cmd);
  void ApplySteering(const RoverCommand& cmd);
  void ApplyDrive(const RoverCommand& cmd, double dt, RoverState* st, PerWheel<double>* torque,
                  PerWheel<double>* gear_power);
  void ApplyContacts(const VehicleDescription& v, double dt, RoverState* st);
  void FollowWithCollisions(RoverState* st);
  void SummariseCollisions(double dt, RoverState* st);
  void ReadOut(const VehicleDescription& v, double dt, const Eigen::Vector3d& velocity_before,
               const PerWheel<double>& speed_before, const PerWheel<double>& torque,
               const PerWheel<double>& gear_power, RoverState* st);
  void SaveCoordinates(MultibodyCoordinates* c) const;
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

MultibodyRover::MultibodyRover(const VehicleDescription& v, const MultibodyRoverOptions& o, WheelContacts contacts)
    : impl_(std::make_unique<Impl>()), vehicle_(v) {
  SELENE_THROW_UNLESS(o.step_s >= 0 && o.step_s <= 0.01, "multibody step {} s must lie in (0, 0.01] (0: the "
                      "contacts' validated step)", o.step_s);
  SELENE_THROW_UNLESS(std::abs(o.start_pitch) < 1.2, "start pitch {} rad must lie within +-1.2", o.start_pitch);
  SELENE_THROW_UNLESS(std::abs(o.start_roll) < 1.2, "start roll {} rad must lie within +-1.2", o.start_roll);
  SELENE_THROW_UNLESS(o.gravity > 0 && o.gravity < 30, "gravity {} m/s^2 must lie in (0, 30)", o.gravity);
  const int n = v.wheel_count();
  SELENE_THROW_UNLESS(n >= 2 && n <= kMaxWheels && n % 2 == 0, "vehicle '{}' has {} wheels: expected pairs, 2 to {}",
                      v.name, n, kMaxWheels);
  SELENE_THROW_UNLESS(static_cast<int>(contacts.size()) == n,
                      "vehicle '{}' has {} wheels but {} wheel contacts were given", v.name, n, contacts.size());
  for (const auto& c : contacts) SELENE_THROW_UNLESS(c != nullptr, "every wheel needs a WheelContact");
  Impl& m = *impl_;
  m.opt = o;
  if (m.opt.step_s == 0) {
    m.opt.step_s = contacts[0]->ValidatedStep();
    for (const auto& c : contacts) m.opt.step_s = std::min(m.opt.step_s, c->ValidatedStep());
  }
  const double dt = m.opt.step_s;
  m.contacts = std::move(contacts);
  m.wheels = n;
  const double r = v.wheel_radius_m, h = v.cg_height_m;
  for (int k = 0; k < n; ++k) {
    m.wx[k] = v.wheels[k].x_m;
    m.wy[k] = v.wheels[k].y_m;
  }
  const double base_mass = v.chassis_mass_kg + v.cabin_mass_kg;
  // a wheel's mass split over its three links: upright, hub, wheel; a
  // wheel without a link of them leaves its share to the link above
  const double m_up = 0.2 * v.wheel_mass_kg, m_hub = 0.2 * v.wheel_mass_kg, m_wheel = 0.6 * v.wheel_mass_kg;
  const double rotor = v.drive_motor.rotor_inertia * v.drive_motor.gear_ratio * v.drive_motor.gear_ratio;
  const btVector3 small_inertia(0.01, 0.01, 0.01);
  const btVector3 wheel_inertia(m_wheel * (3 * r * r + v.wheel_width_m * v.wheel_width_m) / 12,
                                0.5 * m_wheel * r * r + rotor,
                                m_wheel * (3 * r * r + v.wheel_width_m * v.wheel_width_m) / 12);
  const bool rocker_bogie = v.suspension == SuspensionKind::kRockerBogie;
  m.link_count = rocker_bogie ? 4 : n;  // rockers and bogies, or a wishbone per wheel
  for (int k = 0; k < n; ++k) m.link_count += v.wheels[k].steered ? 2 : 1;
  SELENE_DEMAND(m.link_count <= kMaxRoverJoints);
  m.body = std::make_unique<btMultiBody>(m.link_count, base_mass, btVector3(v.inertia_xx, v.inertia_yy, v.inertia_zz),
                                         false, false);
  int next = 0;
  // a wheel below `parent` at `offset` from its centre of mass: the steer
  // hub (steered wheels), then the wheel on its spin joint
  const auto add_wheel = [&](int k, int parent, const btVector3& offset) {
    Impl::WheelLinks& l = m.links[k];
    int above = parent;
    btVector3 at = offset;
    if (v.wheels[k].steered) {
      l.steer = next++;
      m.body->setupRevolute(l.steer, m_hub, small_inertia, above, btQuaternion::getIdentity(), btVector3(0, 0, 1), at,
                            btVector3(0, 0, 0), true);
      above = l.steer;
      at = btVector3(0, 0, 0);
    }
    l.spin = next++;
    m.body->setupRevolute(l.spin, m_wheel, wheel_inertia, above, btQuaternion::getIdentity(), btVector3(0, 1, 0), at,
                          btVector3(0, 0, 0), true);
  };
  if (!rocker_bogie) {
    for (int k = 0; k < n; ++k) {
      Impl::WheelLinks& l = m.links[k];
      l.suspension = next++;
      m.body->setupPrismatic(l.suspension, m_up + (v.wheels[k].steered ? 0.0 : m_hub), small_inertia, -1,
                             btQuaternion::getIdentity(), btVector3(0, 0, 1), btVector3(m.wx[k], m.wy[k], r - h),
                             btVector3(0, 0, 0), true);
      add_wheel(k, l.suspension, btVector3(0, 0, 0));
    }
  } else {
    // per side: the rocker pivoted on the body carries the front wheel and
    // the bogie, which carries the middle and rear wheels; their centres of
    // mass at their pivots, their inertia a bar's between their ends
    const RockerBogieGeometry& g = v.rocker_bogie;
    const double zc = r - h;  // the wheel centres below the centre of mass
    const double x_front = v.wheels[0].x_m, x_mid = v.wheels[2].x_m, x_rear = v.wheels[4].x_m;
    const double rest = m_up + m_hub;  // each wheel's share beyond its wheel link, less a steer hub's
    const auto rod = [](double mass, double length) {
      const double i = std::max(mass * length * length / 12, 1e-6);
      return btVector3(i, i, i);
    };
    for (int sd = 0; sd < 2; ++sd) {
      const int front = sd, mid = 2 + sd, rear = 4 + sd;
      const double y = v.wheels[front].y_m;
      const auto extra = [&](int k) { return v.wheels[k].steered ? rest - m_hub : rest; };
      m.rocker_link[sd] = next++;
      const double rocker_mass = g.rocker_mass_kg + extra(front);
      m.body->setupRevolute(m.rocker_link[sd], rocker_mass, rod(rocker_mass, x_front - g.bogie_pivot_x_m), -1,
                            btQuaternion::getIdentity(), btVector3(0, 1, 0),
                            btVector3(g.rocker_pivot_x_m, y, zc + g.rocker_pivot_height_m), btVector3(0, 0, 0), true);
      add_wheel(front, m.rocker_link[sd], btVector3(x_front - g.rocker_pivot_x_m, 0, -g.rocker_pivot_height_m));
      m.bogie_link[sd] = next++;
      const double bogie_mass = g.bogie_mass_kg + extra(mid) + extra(rear);
      m.body->setupRevolute(m.bogie_link[sd], bogie_mass, rod(bogie_mass, x_mid - x_rear), m.rocker_link[sd],
                            btQuaternion::getIdentity(), btVector3(0, 1, 0),
                            btVector3(g.bogie_pivot_x_m - g.rocker_pivot_x_m, 0,
                                      g.bogie_pivot_height_m - g.rocker_pivot_height_m),
                            btVector3(0, 0, 0), true);
      add_wheel(mid, m.bogie_link[sd], btVector3(x_mid - g.bogie_pivot_x_m, 0, -g.bogie_pivot_height_m));
      add_wheel(rear, m.bogie_link[sd], btVector3(x_rear - g.bogie_pivot_x_m, 0, -g.bogie_pivot_height_m));
    }
    // the rocker's inertia about its pivot with everything it carries, for
    // the differential's and the stops' stiffness
    const double wheel_all = v.wheel_mass_kg;
    const auto sq = [](double a, double b) { return a * a + b * b; };
    const double i_rocker =
        wheel_all * sq(x_front - g.rocker_pivot_x_m, g.rocker_pivot_height_m) +
        (g.bogie_mass_kg + 2 * wheel_all) * sq(g.bogie_pivot_x_m - g.rocker_pivot_x_m,
                                                g.bogie_pivot_height_m - g.rocker_pivot_height_m);
    const double i_bogie = wheel_all * (sq(x_mid - g.bogie_pivot_x_m, g.bogie_pivot_height_m) +
                                        sq(x_rear - g.bogie_pivot_x_m, g.bogie_pivot_height_m));
    const double omega = std::min(2 * std::numbers::pi * kDifferentialHz, kDifferentialOmegaDt / dt);
    m.rocker_bogie.differential_stiffness_N_m_rad = i_rocker * omega * omega;
    m.rocker_bogie.differential_damping_N_m_s_rad = 2 * kDifferentialDampingRatio * i_rocker * omega;
    m.rocker_bogie.rocker_travel_rad = g.rocker_travel_rad;
    m.rocker_bogie.bogie_travel_rad = g.bogie_travel_rad;
    m.rocker_bogie.stop_stiffness_N_m_rad = std::min(i_rocker, i_bogie) * omega * omega;
    m.rocker_bogie.pivot_damping_N_m_s_rad = kPivotDampingPerStep * std::min(i_rocker, i_bogie) / dt;
  }
  SELENE_DEMAND(next == m.link_count);
  m.body->finalizeMultiDof();
  for (int k = 0; k < n; ++k) m.contact_mass[k] = m_wheel + wheel_inertia.y() / (r * r);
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
    for (int k = 0; k < n; ++k) {
      auto& w = m.wheel_colliders[k];
      w = std::make_unique<btMultiBodyLinkCollider>(m.body.get(), m.links[k].spin);
      w->setCollisionShape(m.wheel_shape.get());
      w->setFriction(c.friction);
      w->setContactStiffnessAndDamping(c.contact_stiffness_N_m, c.contact_damping_N_s_m);
      m.world.addCollisionObject(w.get(), kGroupWheel, kGroupRock);
      m.body->getLink(m.links[k].spin).m_collider = w.get();
    }
    btAlignedObjectArray<btQuaternion> rot;
    btAlignedObjectArray<btVector3> pos;
    m.body->forwardKinematics(rot, pos);
    m.body->updateCollisionObjectWorldTransforms(rot, pos);
    m.MoveWindow(o.start.x(), o.start.y());
    m.UpdateRocks(o.start.x(), o.start.y());
  }
  // the templates' parameters
  m.wishbone.preload_N = base_mass * o.gravity / static_cast<double>(n);  // each carries its share at nominal
  m.wishbone.stiffness_N_m = v.spring_stiffness_N_m * v.spring_mount_fraction;
  m.wishbone.damping_N_s_m = v.damping_N_s_m;
  m.wishbone.travel_m =
      std::max(v.ride_height_max_m - v.ride_height_nominal_m, v.ride_height_nominal_m - v.ride_height_min_m) +
      kBumpTravel;
  m.wishbone.stop_stiffness_N_m = kStopStiffness;
  m.steering.kind = v.steering;
  m.steering.wheels = n;
  for (int k = 0; k < n; ++k) {
    m.steering.steered[k] = v.wheels[k].steered;
    m.steering.wheel_x[k] = m.wx[k];
    m.steering.wheel_y[k] = m.wy[k];
  }
  m.steering.max_angle_rad = v.max_steer_rad;
  // the servo as the options give it, held below what the explicit step
  // keeps stable for the wheel's yaw inertia (hub and wheel)
  {
    const double yaw_inertia = small_inertia.z() + wheel_inertia.z();
    m.steering.servo_stiffness_N_m_rad = std::min(o.steer_stiffness, yaw_inertia * (0.6 / dt) * (0.6 / dt));
    m.steering.servo_damping_N_m_s_rad = std::min(o.steer_damping, yaw_inertia * 1.5 / dt);
  }
  m.drive = v.drive;
  m.drive.motor = v.drive_motor;
  m.drive.wheel_inertia_kg_m2 = wheel_inertia.y();
  state_.wheels = n;
  state_.imu = InitialImuState(o.imu);
  m.omega.resize(m.link_count + 1);
  m.vel.resize(m.link_count + 1);
  state_.position = E(m.body->getBasePos());
  for (int k = 0; k < n; ++k) state_.contact_history[k] = m.contacts[k]->history();
  state_.window_x = m.window_x;
  state_.window_y = m.window_y;
  state_.rocks_x = m.rocks_x;
  state_.rocks_y = m.rocks_y;
  m.SaveCoordinates(&state_.coordinates);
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

PerWheel<double> MultibodyRover::wheel_x() const { return impl_->wx; }
PerWheel<double> MultibodyRover::wheel_y() const { return impl_->wy; }

void MultibodyRover::Impl::SaveCoordinates(MultibodyCoordinates* c) const {
  const btQuaternion q = body->getWorldToBaseRot();
  c->world_to_base = {q.x(), q.y(), q.z(), q.w()};
  const btVector3 p = body->getBasePos(), vb = body->getBaseVel(), w = body->getBaseOmega();
  c->base_position = {p.x(), p.y(), p.z()};
  c->base_velocity = {vb.x(), vb.y(), vb.z()};
  c->base_omega = {w.x(), w.y(), w.z()};
  c->joints = link_count;
  for (int j = 0; j < link_count; ++j) {
    c->q[j] = body->getJointPos(j);
    c->qd[j] = body->getJointVel(j);
  }
}

void MultibodyRover::Impl::ApplySuspension(const VehicleDescription& v, const RoverCommand& cmd) {
  btMultiBody& b = *body;
  if (v.suspension == SuspensionKind::kRockerBogie) {
    RockerBogieInput in;
    for (int sd = 0; sd < 2; ++sd) {
      in.rocker[sd] = b.getJointPos(rocker_link[sd]);
      in.rocker_rate[sd] = b.getJointVel(rocker_link[sd]);
      in.bogie[sd] = b.getJointPos(bogie_link[sd]);
      in.bogie_rate[sd] = b.getJointVel(bogie_link[sd]);
    }
    RockerBogieOutput out;
    StepRockerBogie(rocker_bogie, in, &out);
    for (int sd = 0; sd < 2; ++sd) {
      b.addJointTorque(rocker_link[sd], out.rocker_torque[sd]);
      b.addJointTorque(bogie_link[sd], out.bogie_torque[sd]);
    }
    return;
  }
  const double ride = cmd.ride_height < 0 ? v.ride_height_nominal_m
                                          : std::clamp(cmd.ride_height, v.ride_height_min_m, v.ride_height_max_m);
  const double q0 = -(ride - v.ride_height_nominal_m);  // wheel position along body z for that ride height
  for (int k = 0; k < wheels; ++k) {
    const int s = links[k].suspension;
    DoubleWishboneOutput out;
    StepDoubleWishbone(wishbone, {b.getJointPos(s), b.getJointVel(s), q0}, &out);
    b.addJointTorque(s, out.force_N);
  }
}

void MultibodyRover::Impl::ApplySteering(const RoverCommand& cmd) {
  btMultiBody& b = *body;
  SteeringInput in;
  in.command = cmd.steer;
  for (int k = 0; k < wheels; ++k) {
    if (links[k].steer < 0) continue;
    in.angle[k] = b.getJointPos(links[k].steer);
    in.rate[k] = b.getJointVel(links[k].steer);
  }
  SteeringOutput out;
  StepSteering(steering, in, &out);
  for (int k = 0; k < wheels; ++k)
    if (links[k].steer >= 0) b.addJointTorque(links[k].steer, out.torque[k]);
}

void MultibodyRover::Impl::ApplyDrive(const RoverCommand& cmd, double dt, RoverState* st, PerWheel<double>* torque,
                                      PerWheel<double>* gear_power) {
  btMultiBody& b = *body;
  for (int k = 0; k < wheels; ++k) {
    DriveOutput out;
    StepDrive(drive, {cmd.wheel_speed[k], b.getJointVel(links[k].spin), st->ground_torque[k], dt}, &st->drive[k], &out);
    b.addJointTorque(links[k].spin, out.joint_torque_N_m);
    (*torque)[k] = out.joint_torque_N_m;
    (*gear_power)[k] = out.motor.gear_loss_power;
    st->copper_loss_J += out.motor.copper_loss_power * dt;
    st->motor_damping_loss_J += out.motor.damping_loss_power * dt;
    st->motor_current[k] = out.motor.current;
    st->motor_voltage[k] = out.motor.voltage;
    st->electrical_energy_J += out.motor.electrical_power * dt;
  }
}

void MultibodyRover::Impl::ApplyContacts(const VehicleDescription& v, double dt, RoverState* st) {
  btMultiBody& b = *body;
  for (int k = 0; k < wheels; ++k) {
    const int w = links[k].spin;
    WheelContactInput in;
    in.center = E(b.localPosToWorld(w, btVector3(0, 0, 0)));
    in.axle = E(b.localDirToWorld(w, btVector3(0, 1, 0))).normalized();
    in.linear_velocity = E(b.localDirToWorld(w, vel[w + 1]));
    in.angular_velocity = E(b.localDirToWorld(w, omega[w + 1]));
    in.radius = v.wheel_radius_m;
    in.width = v.wheel_width_m;
    in.effective_mass = contact_mass[k];
    in.dt = dt;
    WheelContactOutput out;
    contacts[k]->Compute(in, &out);
    st->contact_history[k] = contacts[k]->history();
    st->normal_force[k] = out.normal_force;
    st->sinkage[k] = out.penetration;
    st->slip[k] = out.slip;
    st->slip_angle[k] = out.slip_angle;
    st->ground_torque[k] = out.torque.dot(in.axle);
    if (out.in_contact) {
      b.addLinkForce(w, B(out.force));
      b.addLinkTorque(w, B(out.torque));
    }
  }
}

void MultibodyRover::Impl::FollowWithCollisions(RoverState* st) {
  if (!body_collider) return;
  const btVector3 p = body->getBasePos();
  if (std::max(std::abs(p.x() - window_x), std::abs(p.y() - window_y)) > 0.25 * opt.collision.window_m) {
    MoveWindow(p.x(), p.y());
    ++st->collision_window_moves;
  }
  if (std::hypot(p.x() - rocks_x, p.y() - rocks_y) > 0.1 * opt.collision.rock_radius_m) UpdateRocks(p.x(), p.y());
  st->window_x = window_x;
  st->window_y = window_y;
  st->rocks_x = rocks_x;
  st->rocks_y = rocks_y;
}

void MultibodyRover::Impl::SummariseCollisions(double dt, RoverState* st) {
  if (!body_collider) return;
  // what the collisions did over the step: impulses over the step length
  st->body_contact_force = 0;
  st->rock_contacts = 0;
  st->active_rocks = static_cast<int>(rocks.size());
  btDispatcher* d = world.getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* mf = d->getManifoldByIndexInternal(i);
    const bool on_body = mf->getBody0() == body_collider.get() || mf->getBody1() == body_collider.get();
    const bool rock = mf->getBody0()->getBroadphaseHandle()->m_collisionFilterGroup == kGroupRock ||
                      mf->getBody1()->getBroadphaseHandle()->m_collisionFilterGroup == kGroupRock;
    for (int c = 0; c < mf->getNumContacts(); ++c) {
      const btManifoldPoint& pt = mf->getContactPoint(c);
      if (pt.getDistance() > 0.01) continue;
      if (on_body) st->body_contact_force += pt.getAppliedImpulse() / dt;
      if (rock) ++st->rock_contacts;
    }
  }
}

void MultibodyRover::Impl::ReadOut(const VehicleDescription& v, double dt, const Eigen::Vector3d& velocity_before,
                                   const PerWheel<double>& speed_before, const PerWheel<double>& torque,
                                   const PerWheel<double>& gear_power, RoverState* st) {
  btMultiBody& b = *body;
  st->time_s += dt;
  st->position = E(b.getBasePos());
  st->velocity = E(b.getBaseVel());
  st->angular_velocity = E(b.getBaseOmega());
  const btQuaternion world_to_base = b.getWorldToBaseRot();
  btMatrix3x3(world_to_base.inverse()).getEulerYPR(st->yaw, st->pitch, st->roll);
  // IMU: angular rate and specific force (acceleration minus gravity) in
  // body axes
  {
    const Eigen::Vector3d accel = (st->velocity - velocity_before) / dt - Eigen::Vector3d(0, 0, -opt.gravity);
    const Eigen::Vector3d a_body = E(quatRotate(world_to_base, B(accel)));
    const Eigen::Vector3d w_body = E(quatRotate(world_to_base, B(st->angular_velocity)));
    ImuOutput imu;
    StepImu(opt.imu, {w_body.x(), w_body.y(), w_body.z()}, {a_body.x(), a_body.y(), a_body.z()}, dt, &st->imu, &imu);
    if (imu.sampled) {
      st->imu_gyro = imu.gyro;
      st->imu_accel = imu.accel;
      ++st->imu_samples;
    }
  }
  for (int sd = 0; sd < 2 && rocker_link[0] >= 0; ++sd) {
    st->rocker[sd] = b.getJointPos(rocker_link[sd]);
    st->bogie[sd] = b.getJointPos(bogie_link[sd]);
  }
  for (int k = 0; k < wheels; ++k) {
    const int w = links[k].spin;
    // joint work over the step with the mean joint speed (the torque is held)
    const double w_mean = 0.5 * (speed_before[k] + b.getJointVel(w));
    st->wheel_work_J += torque[k] * w_mean * dt;
    st->gear_loss_J += gear_power[k] * dt;
    if (links[k].suspension >= 0) {
      st->suspension[k] = b.getJointPos(links[k].suspension);
    } else {
      // the wheel centre above its nominal place, in the body frame
      const btVector3 c = quatRotate(world_to_base, b.localPosToWorld(w, btVector3(0, 0, 0)) - b.getBasePos());
      st->suspension[k] = c.z() - (v.wheel_radius_m - v.cg_height_m);
    }
    st->steer[k] = links[k].steer >= 0 ? b.getJointPos(links[k].steer) : 0.0;
    st->wheel_speed[k] = b.getJointVel(w);
    st->wheel_angle[k] = b.getJointPos(w);
    EncoderOutput enc;
    StepEncoder(opt.encoder, st->wheel_angle[k], dt, &st->encoders[k], &enc);
    st->encoder_count[k] = enc.count;
    st->encoder_speed[k] = enc.speed;
  }
  SaveCoordinates(&st->coordinates);
}

void MultibodyRover::Step(const RoverCommand& cmd) {
  Impl& m = *impl_;
  btMultiBody& b = *m.body;
  const double dt = m.opt.step_s;
  b.compTreeLinkVelocities(&m.omega[0], &m.vel[0]);
  PerWheel<double> torque{}, gear_power{}, speed_before{};
  for (int k = 0; k < m.wheels; ++k) speed_before[k] = b.getJointVel(m.links[k].spin);
  m.ApplySuspension(vehicle_, cmd);
  m.ApplySteering(cmd);
  m.ApplyContacts(vehicle_, dt, &state_);  // first: the drive steps against the ground's torque
  m.ApplyDrive(cmd, dt, &state_, &torque, &gear_power);
  const Eigen::Vector3d velocity_before = E(b.getBaseVel());
  m.FollowWithCollisions(&state_);
  m.world.stepSimulation(dt, 0, dt);
  m.SummariseCollisions(dt, &state_);
  m.ReadOut(vehicle_, dt, velocity_before, speed_before, torque, gear_power, &state_);
}

int MultibodyRover::Advance(double tick_dt_s, const RoverCommand& command) {
  const double step = impl_->opt.step_s;
  const long steps = std::lround(tick_dt_s / step);
  SELENE_THROW_UNLESS(steps >= 1 && std::abs(static_cast<double>(steps) * step - tick_dt_s) <= 1e-9 * tick_dt_s,
                      "a tick of {} s is not a whole number of the rover's {} s steps", tick_dt_s, step);
  for (long k = 0; k < steps; ++k) Step(command);
  return static_cast<int>(steps);
}

void MultibodyRover::Restore(const RoverState& s) {
  Impl& m = *impl_;
  SELENE_THROW_UNLESS(s.wheels == m.wheels && s.coordinates.joints == m.link_count,
                      "a rover state of {} wheels and {} joints does not fit vehicle '{}' ({} wheels, {} joints)",
                      s.wheels, s.coordinates.joints, vehicle_.name, m.wheels, m.link_count);
  btMultiBody& b = *m.body;
  const MultibodyCoordinates& c = s.coordinates;
  b.setWorldToBaseRot(btQuaternion(c.world_to_base[0], c.world_to_base[1], c.world_to_base[2], c.world_to_base[3]));
  b.setBasePos(btVector3(c.base_position[0], c.base_position[1], c.base_position[2]));
  b.setBaseVel(btVector3(c.base_velocity[0], c.base_velocity[1], c.base_velocity[2]));
  b.setBaseOmega(btVector3(c.base_omega[0], c.base_omega[1], c.base_omega[2]));
  for (int j = 0; j < m.link_count; ++j) {
    b.setJointPos(j, c.q[j]);
    b.setJointVel(j, c.qd[j]);
  }
  for (int k = 0; k < m.wheels; ++k) m.contacts[k]->set_history(s.contact_history[k]);
  if (m.body_collider) {
    if (s.window_x != m.window_x || s.window_y != m.window_y) m.MoveWindow(s.window_x, s.window_y);
    if (s.rocks_x != m.rocks_x || s.rocks_y != m.rocks_y) m.UpdateRocks(s.rocks_x, s.rocks_y);
    // Bullet's contact cache belongs to the motion it came from
    btOverlappingPairCache* pairs = m.world.getBroadphase()->getOverlappingPairCache();
    pairs->cleanProxyFromPairs(m.body_collider->getBroadphaseHandle(), &m.dispatcher);
    for (int k = 0; k < m.wheels; ++k)
      pairs->cleanProxyFromPairs(m.wheel_colliders[k]->getBroadphaseHandle(), &m.dispatcher);
    btAlignedObjectArray<btQuaternion> rot;
    btAlignedObjectArray<btVector3> pos;
    b.forwardKinematics(rot, pos);
    b.updateCollisionObjectWorldTransforms(rot, pos);
  }
  state_ = s;
}

void PlaceOnGround(const VehicleDescription& v, const GroundFn& wheels, double x, double y, double yaw,
                   MultibodyRoverOptions* o) {
  SELENE_THROW_UNLESS(wheels != nullptr, "placing the rover needs a ground");
  const double r = v.wheel_radius_m;
  const int n = v.wheel_count();
  PerWheel<double> u{}, w{};
  for (int k = 0; k < n; ++k) {
    u[k] = v.wheels[k].x_m;
    w[k] = v.wheels[k].y_m;
  }
  const auto ground_at = [&](double px, double py, double* z, Eigen::Vector3d* normal) {
    SELENE_THROW_UNLESS(wheels(px, py, z, normal), "no ground under the rover's wheels at ({:.2f}, {:.2f}) to start on",
                        px, py);
  };
  // the plane through the ground under the wheels, by least squares in the
  // heading's axes; the layout is symmetric about both, so the height,
  // the slope along and the slope across decouple
  const Eigen::Vector3d f(std::cos(yaw), std::sin(yaw), 0), l(-std::sin(yaw), std::cos(yaw), 0);
  double mean = 0, suz = 0, suu = 0, swz = 0, sww = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(x, y, 0) + u[k] * f + w[k] * l;
    double z = 0;
    Eigen::Vector3d normal;
    ground_at(p.x(), p.y(), &z, &normal);
    mean += z / static_cast<double>(n);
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
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d c = start + rot * Eigen::Vector3d(u[k], w[k], r);
    double z = 0;
    Eigen::Vector3d nz;
    ground_at(c.x(), c.y(), &z, &nz);
    Eigen::Vector3d down = -(nz - nz.dot(axle) * axle);
    if (down.norm() < 1e-9 || nz.z() <= 1e-9) continue;  // no rim point towards that ground
    down.normalize();
    const double gap = (c + r * down - Eigen::Vector3d(c.x(), c.y(), z)).dot(nz);
    lift = std::max(lift, -gap / nz.z());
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
  p.wheels = rover.wheel_count();
  p.wheel_x = rover.wheel_x();
  p.wheel_y = rover.wheel_y();
  for (int k = 0; k < p.wheels; ++k) p.unsteered[k] = !v.wheels[k].steered;
  if (v.steering == SteeringKind::kDoubleAckermann) {
    // the tightest turn: where the first steered wheel (the inner front)
    // reaches the limit, tan d = x kappa / (1 - y kappa) on the inside
    const double t = std::tan(v.max_steer_rad);
    p.max_curvature = 1e300;
    for (int k = 0; k < p.wheels; ++k)
      if (v.wheels[k].steered)
        p.max_curvature = std::min(p.max_curvature, t / (std::abs(v.wheels[k].x_m) + std::abs(v.wheels[k].y_m) * t));
  }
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
