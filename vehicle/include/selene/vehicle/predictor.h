// The operator's predictor for a delayed link (predictive display).
//
// The operator holds the newest telemetry that has come down (the rover's
// pose and speeds at rover time t_tel) and every command sent, each with
// the rover time it takes effect (send time + uplink delay). To show where
// the rover will be when the command being sent now arrives, the predictor
// starts from that telemetry and runs the rover's own velocity-mode
// controller (acceleration, jerk and yaw limits of the vehicle file) on the
// commands in flight, with a kinematic chassis on the operator's copy of the
// terrain (heading from the yaw rate, ground speed projected onto the slope
// along the heading, height and attitude from the plane through the six
// wheels' contacts: stance.h).
//
// It corrects itself as telemetry comes in: each prediction starts afresh
// from the newest sample. Beside it runs a shadow of the rover's controller
// on the same commands, so the operator knows the limited command the
// rover was following at each sample; the measured response to it (ground
// speed over limited speed, yaw rate over limited yaw rate: slip and skid)
// is learnt as two gains applied to what it predicts.
#pragma once

#include <deque>
#include <vector>

#include "selene/vehicle/stance.h"
#include "selene/vehicle/velocity_controller.h"
#include "selene/vehicle/wheel_contact.h"

namespace selene::vehicle {

struct PredictorParams {
  VelocityControllerParams controller;  // the rover's (ControllerParamsFor)
  double step_s = 0.02;                 // integration step
  double gain_time_constant_s = 5.0;    // how fast the slip/skid gains follow the measurements
  double min_gain = 0.3, max_gain = 1.2;
  // the wheels the chassis stands on (StanceGeometryOf the vehicle file);
  // all zero: attitude from the ground's normal at the one point below
  StanceGeometry stance;
  // the centre of mass above the contact plane (the vehicle file's
  // cg_height_m): predicted z is the centre of mass's, as the telemetry's;
  // 0: the ground's height
  double cg_height_m = 0;
};

struct PredictorTelemetry {
  double t_s = 0;          // rover time of the sample
  double x = 0, y = 0, z = 0, yaw = 0;
  double v = 0, w = 0;     // measured forward ground speed and yaw rate
};

struct PredictedPose {
  double t_s = 0;
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0, roll = 0;
  double v = 0, w = 0;
};

class Predictor {
 public:
  // ground: the operator's terrain (may be null: flat at z = 0). Throws
  // selene::Error on bad parameters.
  Predictor(const PredictorParams& params, GroundFn ground);

  // A command as the rover will apply it: from rover time apply_s on.
  // Commands must come in non-decreasing apply time.
  void OnCommand(double apply_s, double v, double w);
  // The newest telemetry that has reached the operator.
  void OnTelemetry(const PredictorTelemetry& t);
  bool has_telemetry() const { return has_telemetry_; }

  // The pose at rover time t_s (>= the newest telemetry's time); path, when
  // given, receives the poses every sample_s on the way.
  PredictedPose Predict(double t_s, std::vector<PredictedPose>* path = nullptr, double sample_s = 0.1) const;

  double speed_gain() const { return k_v_; }
  double yaw_gain() const { return k_w_; }

 private:
  struct Command {
    double apply_s, v, w;
  };
  // the command in force at rover time t (zero before the first)
  const Command* CommandAt(double t) const;
  PredictorParams p_;
  GroundFn ground_;
  std::deque<Command> commands_;
  PredictorTelemetry tel_;
  bool has_telemetry_ = false;
  VelocityControllerState shadow_;  // the rover's controller, as the operator models it
  double shadow_t_ = 0;
  double k_v_ = 1.0, k_w_ = 1.0;
};

}  // namespace selene::vehicle
