// Cameras: pinhole intrinsics, poses and mounts.
//
// Camera frame (as OpenCV and ROS optical frames): x right, y down, z
// forward; a camera's pose maps camera to world (ENU, metres). Pixel (u, v)
// has its origin at the top-left corner of the image, pixel centres at
// half-integers: a point at camera coordinates (x, y, z) lands at
// u = fx x / z + cx, v = fy y / z + cy.
#pragma once

#include <Eigen/Geometry>

#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::render {

struct Intrinsics {
  int width = 640, height = 480;
  double fx = 500, fy = 500, cx = 320, cy = 240;
  double near_m = 0.05, far_m = 5000;

  // Square pixels, principal point at the image centre. Throws selene::Error
  // for a size outside [1, 8192] or a field of view outside (0, 170) deg.
  static Intrinsics FromHorizontalFov(int width, int height, double hfov_deg);
  void Validate() const;  // throws selene::Error naming the bad value
};

struct Camera {
  Intrinsics intrinsics;
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();
};

// Pose of a camera at eye looking at target, image "up" towards up.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// The rover's body (chassis centre of mass) in the world: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3d BodyToWorld(const vehicle::RoverState& state);

// A mast on the chassis with a pan/tilt head and a stereo pair on it.
// Body frame: x forward, y left, z up, from the chassis centre of mass.
struct MastMount {
  Eigen::Vector3d head_body{0.6, 0.0, 1.6};  // pan/tilt axis intersection
  double pan_rad = 0;   // about body z, + to the left
  double tilt_rad = -0.35;  // about the head's y, + up
  double baseline_m = 0.3;  // stereo pair, centred on the head
};

// The mast of a vehicle as Selene draws it: near the front of the body
// (0.45 of its length ahead of the centre), its head 0.5 m above the body's
// top, so that the camera at the default tilt (-20 deg) sees the ground in
// front of the rover, not its own deck.
Eigen::Vector3d MastHeadFor(const vehicle::VehicleDescription& vehicle);

enum class Eye { kCentre, kLeft, kRight };

// Pose of a mast camera on a rover in a state.
Eigen::Isometry3d MastCameraPose(const vehicle::RoverState& state, const MastMount& mount, Eye eye = Eye::kCentre);

// OpenGL matrices for a camera: view (world relative to origin -> GL eye
// frame: x right, y up, looking down -z) and projection (clip space with
// image row 0 at the top of NDC). origin: the scene origin subtracted from
// world coordinates before they become floats.
Eigen::Matrix4d GlView(const Eigen::Isometry3d& camera_to_world, const Eigen::Vector3d& origin);
Eigen::Matrix4d GlProjection(const Intrinsics& k);

}  // namespace selene::render
