// The camera view of `selene run` (render.enabled): in real time on the
// render thread from the newest published state; in batch synchronously on
// the sim thread at the camera rate in simulation time (reproducible
// frames). Each frame may be saved (render.save_every) and, with comms on,
// carries the LSOS render-based line of sight to the base beside the
// terrain ray, drawn as the green/red debug line.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "selene/render/render_params.h"
#include "selene/render/render_thread.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/mission_params.h"

namespace selene::session {

class RunRender {
 public:
  // Opens nothing yet: the GL context belongs to the thread that renders.
  RunRender(const render::RenderParams& params, const vehicle::MissionParams& mission, const SimClock& clock,
            bool realtime, const std::filesystem::path& out_dir);
  ~RunRender();
  RunRender(const RunRender&) = delete;
  RunRender& operator=(const RunRender&) = delete;

  // Sim thread, once per tick after the models stepped; state may be null
  // (no multibody rover: the rover stands at the start).
  void OnTick(int64_t tick, const vehicle::RoverState* state);
  // Sim thread, after its last tick: frees the batch renderer and its GL
  // context on the thread they are current on. Idempotent; OnTick after it
  // opens them again.
  void EndOfSimThread() noexcept;
  // Stops the render thread; the report's "render" section (with "error"
  // when the render thread failed: the run itself went on).
  nlohmann::json Finish();
  // Each frame, JPEG-encoded, to fn with the simulated time of the state it
  // shows, on the thread that rendered it (for the ROS 2 camera topics).
  // Set it before the first tick; fn must not block.
  using JpegSink = std::function<void(double stamp_s, const std::vector<uint8_t>& jpeg)>;
  void SetJpegSink(JpegSink fn);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace selene::session
