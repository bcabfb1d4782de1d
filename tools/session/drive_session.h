// `selene drive`: the operator in the loop across the Earth–Moon link.
//
// Rover side (sim thread): the multibody rover takes the commands that have
// come up the uplink (a rover watchdog stops it when none has arrived for
// a second); its mast camera is rendered on the render thread and the
// frames go down the image link. Operator side (the main thread, every
// ~20 ms): the newest command (console Twist, or a joystick through the
// teleop mapping) goes up the uplink at 10 Hz; telemetry comes down late;
// the predictor says where the rover will be when the command sent now
// arrives; a second renderer draws the view from there, with the predicted
// path, the footprint and the ghost of the last known pose; everything is
// served to the console (Foxglove WebSocket protocol, and the built-in page).
#pragma once

#include "session/command_source.h"

#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "selene/render/render_params.h"
#include "selene/runtime/config.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/multibody_rover.h"

namespace selene::session {

struct DriveOptions {
  std::string bind_address = "127.0.0.1";
  uint16_t port = 8765;
  std::string token;
  std::filesystem::path joystick;     // /dev/input/js* or event*; empty: none
  std::filesystem::path teleop_file;  // empty: hmi_bridge/config/teleop_xbox360.yaml
};

class DriveSession {
 public:
  DriveSession(const Config& config, const vehicle::MissionParams& mission, const render::RenderParams& render,
               const SimClock& clock, const DriveOptions& options);
  ~DriveSession();
  DriveSession(const DriveSession&) = delete;
  DriveSession& operator=(const DriveSession&) = delete;

  std::string console_url() const;
  // Sim thread: the newest command that has come up the link by sim time
  // t (never blocks); the run's watchdog decides whether it is still fresh.
  SourceCommand RoverCommand(double t_s);
  // Sim thread, after each tick: the rover's state for telemetry and the real view.
  void OnTick(int64_t tick, const vehicle::RoverState* state, double battery_soc);
  // Main thread, often (every ~20 ms): the operator's side.
  void Service();
  nlohmann::json Finish();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace selene::session
