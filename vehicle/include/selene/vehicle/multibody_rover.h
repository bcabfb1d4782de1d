// The rover as a Bullet multibody (btMultiBody, Featherstone), built from
// its vehicle file's templates.
//
// Tree: the chassis (with the cabin, one rigid body) is the base. Each
// wheel hangs from its suspension through an optional steer joint
// (revolute about the body z axis; steered wheels only) and its spin joint
// (revolute about the wheel axle). The suspension template decides what
// it hangs from (suspension.h):
//   double_wishbone: a prismatic joint along body z per wheel. It stands for
//     the wishbone four-bar with parallel links, whose upright keeps its
//     orientation and moves the wheel on an arc of the link length; over the
//     travel used here the arc's sideways part stays below a few
//     centimetres, and the vertical motion, spring and damper are the
//     four-bar's. A spring-damper acts on that joint about the commanded
//     ride height (active suspension).
//   rocker_bogie: per side a rocker (revolute about body y) carrying the
//     front wheel and a bogie (revolute about y) carrying the middle and
//     rear wheels, the rockers held opposite by the differential.
// The steering template turns the steer joints through a stiff PD servo
// standing for the steer motor (steering.h), and the drive template drives
// each wheel by its DC motor through the gearbox (drive.h). Ground forces
// come from one WheelContact per wheel.
//
// Step reads as its subsystems: suspension, steering, drive, wheel
// contacts, body collisions, then Bullet integrates and the sensors read
// the result. Everything that changes lives in RoverState, plain data: a
// copy of it restored with Restore steps on to the same bits (Bullet's
// own contact cache of body and rock collisions excepted, see Restore).
//
// Body frame: x forward, y left, z up; world frame: x east, y north, z up.
// Bullet types stay inside the implementation.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "selene/terrain/synthetic.h"
#include "selene/vehicle/dc_motor.h"
#include "selene/vehicle/drive.h"
#include "selene/vehicle/sensors.h"
#include "selene/vehicle/vehicle_description.h"
#include "selene/vehicle/velocity_controller.h"
#include "selene/vehicle/wheel_contact.h"
#include "selene/vehicle/wheel_set.h"

namespace selene::vehicle {

// Collisions of the body with the world beyond the wheel contacts: the
// body's box (VehicleDescription body_*) against a heightfield window of
// the ground streamed around the rover -- a belly on a ridge or a crater
// rim -- and the body and the wheels against rocks near the rover, as
// convex domes. The wheels meet the ground itself through their
// WheelContacts, so the window collides with the body only; the rocks to
// give here are those the terrain grid does not resolve (smaller than
// about two posts), which the wheel contacts cannot see.
struct BodyCollision {
  GroundFn ground;                   // null: no body collisions
  double window_m = 24;              // side of the square heightfield window
  double spacing_m = 0.5;            // its post spacing; the posts lie on the multiples of it
  std::vector<terrain::Rock> rocks;  // x, y, footprint diameter, height above the ground under it
  double rock_radius_m = 15;         // rocks within this distance of the rover are in the world
  double friction = 0.6;
  // The contacts of body and wheels with window and rocks are a stiff
  // spring-damper along the normal (Bullet's implicit contact stiffness
  // and damping) rather than Bullet's default for multibodies, which
  // removes a fraction of the penetration every step as velocity: at the
  // millisecond steps used here, centimetres of depth -- a box corner
  // sliding onto a steep rock face -- became metres per second of
  // rebound. About 5 mm of deflection under the LER's lunar weight, near
  // critical damping.
  double contact_stiffness_N_m = 1e6;
  double contact_damping_N_s_m = 1e5;
};

struct MultibodyRoverOptions {
  double gravity = 1.625;  // m/s^2, down
  double step_s = 0;  // 0: the contacts' validated step (the smallest of the wheels')
  // The start pose: the chassis at this point plus its own z axis times
  // the centre-of-mass height, the wheels at nominal ride height with their
  // lowest points in the chassis plane through `start`. On uneven ground
  // use PlaceOnGround, which finds a pose that stands on it.
  Eigen::Vector3d start{0, 0, 0};  // ground point under the chassis
  double start_yaw = 0;            // rad from +x
  double start_pitch = 0;          // rad, nose up: start aligned with a grade
  double start_roll = 0;           // rad, left side up
  double steer_stiffness = 2e4;    // N m / rad, the steer servo
  double steer_damping = 5e2;      // N m s / rad
  ImuParams imu;                   // at the chassis centre of mass, body axes
  EncoderParams encoder;           // on each wheel's spin joint
  BodyCollision collision;
};

struct RoverCommand {
  PerWheel<double> steer{};        // rad (steered wheels)
  PerWheel<double> wheel_speed{};  // rad/s, drive speed targets
  double ride_height = -1;         // m above the wheel centres' plane; < 0: nominal (double_wishbone)
};

// Bullet's generalised coordinates of the multibody: the base's pose and
// velocity and every joint's position and rate, in the order the rover
// builds its links.
inline constexpr int kMaxRoverJoints = 32;
struct MultibodyCoordinates {
  std::array<double, 4> world_to_base{0, 0, 0, 1};  // quaternion x, y, z, w
  std::array<double, 3> base_position{}, base_velocity{}, base_omega{};
  int joints = 0;
  std::array<double, kMaxRoverJoints> q{}, qd{};
};

struct RoverState {
  int wheels = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // chassis centre of mass, world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0, roll = 0;
  // joint positions/rates; suspension: each wheel centre's height above
  // its nominal place in the body frame (the double wishbone's joint)
  PerWheel<double> steer{}, wheel_speed{}, suspension{};
  PerWheel<double> wheel_angle{};  // spin joint positions, rad
  PerWheel<double> normal_force{}, motor_current{}, motor_voltage{};
  // from the wheel contacts: sinkage (m), slip ratio, slip angle (rad) and
  // the ground's torque about each wheel axle (N m, + along the axle)
  PerWheel<double> sinkage{}, slip{}, slip_angle{}, ground_torque{};
  // rocker_bogie: the rockers' and bogies' angles to the body about body y,
  // left then right (rad, + front end down, as pitch)
  std::array<double, 2> rocker{}, bogie{};
  // sensors: the latest IMU sample (body frame; specific force, so +g up
  // at rest) and the wheel encoders
  Vec3d imu_gyro{}, imu_accel{};
  int64_t imu_samples = 0;
  PerWheel<int64_t> encoder_count{};
  PerWheel<double> encoder_speed{};
  double electrical_energy_J = 0;  // into the drive motors
  // where it went: work of the wheel joints on the rover (torque x joint
  // speed over the step, from Bullet's motion) and the motors' losses
  double wheel_work_J = 0, copper_loss_J = 0, motor_damping_loss_J = 0, gear_loss_J = 0;
  // body collisions over the last step: force on the body box (N) and the
  // number of rock contacts on body and wheels; window re-centrings so far
  double body_contact_force = 0;
  int rock_contacts = 0;
  int64_t collision_window_moves = 0;
  int active_rocks = 0;
  double time_s = 0;

  // What the next step starts from, beyond the readouts above: the
  // multibody's coordinates, each subsystem's state, the sensors', the
  // contacts' memory and where the collision window and rock set stand.
  MultibodyCoordinates coordinates;
  PerWheel<DriveState> drive{};
  ImuState imu;
  PerWheel<EncoderState> encoders{};
  PerWheel<WheelContactHistory> contact_history{};
  double window_x = 0, window_y = 0;  // the collision window's centre (on its lattice)
  double rocks_x = 1e300, rocks_y = 1e300;  // where the rock set was last updated
};

class MultibodyRover {
 public:
  // One contact per wheel of the vehicle (vehicle.wheel_count()). Throws
  // selene::Error on bad options.
  MultibodyRover(const VehicleDescription& vehicle, const MultibodyRoverOptions& options, WheelContacts contacts);
  ~MultibodyRover();
  MultibodyRover(const MultibodyRover&) = delete;
  MultibodyRover& operator=(const MultibodyRover&) = delete;

  // One physics step of step_s().
  void Step(const RoverCommand& command);
  // A tick of tick_dt_s: as many steps as fit it (tick_dt_s a whole number
  // of step_s(), within 1e-9 of it), the command held. Throws
  // selene::Error otherwise. Returns the steps taken.
  int Advance(double tick_dt_s, const RoverCommand& command);
  const RoverState& state() const { return state_; }
  // Puts the rover back to a state this rover had (a copy of state()): the
  // steps after it give the same bits as the steps after the copy did.
  // Bullet's contact cache of body and rock collisions (the warm start of
  // its solver) is cleared, so where the body or a wheel touched the
  // collision window or a rock, the following steps differ from the
  // original ones within the solver's tolerance. Throws selene::Error for a
  // state of another layout.
  void Restore(const RoverState& state);
  const VehicleDescription& vehicle() const { return vehicle_; }
  double step_s() const;  // the physics step in use
  int wheel_count() const { return vehicle_.wheel_count(); }
  // Wheel contact points in the body frame (x, y), for the controller.
  PerWheel<double> wheel_x() const;
  PerWheel<double> wheel_y() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  VehicleDescription vehicle_;
  RoverState state_;
};

// Sets options->start, start_yaw, start_pitch and start_roll so that the
// rover, heading yaw (rad from +x) with its centre over (x, y), starts
// standing on the ground instead of in it: the chassis tilted to the plane
// fitted through the ground under its wheels, and as low as it can be
// with no wheel rim below the ground under that wheel (the measure the
// wheel contacts use) and, when options->collision.ground is set, the body
// box's bottom clear of the collision window made from it (its spacing
// from options->collision; its rocks are not checked). The springs settle
// it from there: where one wheel stands on a rock the others hang and it
// drops onto them. On flat ground this is the plain start at ground level.
// Throws selene::Error where `wheels` has no data under a wheel or the
// ground is too steep for a start pitch the rover accepts.
void PlaceOnGround(const VehicleDescription& vehicle, const GroundFn& wheels, double x, double y, double yaw,
                   MultibodyRoverOptions* options);

// The velocity-mode controller for a rover: its wheel layout (the wheels
// its steering template does not steer held straight; a double_ackermann
// vehicle's tightest turn where its inner front wheel reaches the steer
// limit) and the vehicle file's steer, speed, yaw-rate, acceleration and
// jerk limits.
VelocityControllerParams ControllerParamsFor(const MultibodyRover& rover);

}  // namespace selene::vehicle
