// The render module's part of a scenario: the camera views `selene run`
// renders and `selene render` draws.
//   render.enabled, render.rate_hz, render.width, render.height, render.hfov_deg
//   render.camera (mast | chase), render.mast_pan_deg, render.mast_tilt_deg
//   render.reflectance, render.photometry_file, render.shadows, render.soft_shadows
//   render.shadow_map_size, render.window_m, render.save_every, render.headlights,
//   render.predicted_display_hz
#pragma once

#include <filesystem>
#include <string>

#include "selene/render/camera.h"
#include "selene/render/renderer.h"
#include "selene/runtime/config.h"

namespace selene::render {

struct RenderParams {
  bool enabled = false;
  double rate_hz = 10;
  Intrinsics intrinsics;
  std::string camera = "mast";  // mast: the rover's mast camera; chase: behind and above the rover
  MastMount mast;
  RendererOptions renderer;
  double window_m = 1024;  // terrain square drawn about the start, metres a side
  int64_t save_every = 0;  // write every Nth frame as PNG to OUT/frames (0: none)
  bool headlights = false;
  double predicted_display_hz = 30;  // selene drive's predicted view, time-warped between full renders (0: none)
};

void AddRenderSchema(Schema* schema);
RenderParams RenderParamsFromConfig(const Config& config);

// The view a scenario's camera has of a rover in a state.
Camera ScenarioCamera(const RenderParams& p, const vehicle::RoverState& state);

}  // namespace selene::render
