// The camera view of `selene run` (render.enabled): in real time on the
// render thread from the newest published state; in batch synchronously on
// the sim thread at the camera rate in simulation time (reproducible
// frames). Each frame may be saved (render.save_every) and, with comms on,
// carries the LSOS render-based line of sight to the base beside the
// terrain ray, drawn as the green/red debug line.
#pragma once

#include <filesystem>
#include <memory>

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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace selene::session
