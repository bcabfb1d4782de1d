// Where a rover stands on the ground, from its wheels: each wheel
// rests on the highest ground under its tyre (the wheel's circle swept along
// the heading: an obstacle at horizontal distance d from the wheel's centre
// lifts it by h + sqrt(r^2 - d^2) - r), and the chassis lies on the plane
// fitted through the contacts (least squares). A bump under one wheel of
// six tilts the chassis by a sixth of what a one-point terrain normal would.
// Used for the standing rover of a render, and the predictor's attitude.
#pragma once

#include <array>

#include <Eigen/Core>

#include "selene/vehicle/wheel_contact.h"
#include "selene/vehicle/wheel_set.h"

namespace selene::vehicle {

struct StanceGeometry {
  int wheels = 6;
  PerWheel<double> wheel_x{}, wheel_y{};  // contact points in the body frame (x forward, y left), m
  double wheel_radius_m = 0;                   // 0: each wheel on the one point below its centre
};

struct Stance {
  double z = 0;                                    // the contact plane's height below (x, y)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // the plane's upward unit normal
  double pitch = 0, roll = 0;                      // as RoverState: pitch + nose down, roll + left side up
  int wheels_on_ground = 0;                        // wheels with ground data under them
  bool on_ground = false;                          // false: no ground data at all (flat at z = 0)
};

// The stance at (x, y) with heading yaw. With fewer than three wheels over
// data (or wheels all at one point: a zero geometry) it falls back to the
// ground's own height and normal at (x, y); with no data there either, flat
// at z = 0 and on_ground false.
Stance StanceOnGround(const GroundFn& ground, const StanceGeometry& geometry, double x, double y, double yaw);

// The wheel layout of a vehicle file (VehicleDescription::wheels), wheels
// of its radius.
struct VehicleDescription;
StanceGeometry StanceGeometryOf(const VehicleDescription& v);

}  // namespace selene::vehicle
