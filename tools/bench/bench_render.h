// `selene bench render`: frame rate of a rover's mast-camera view over rough
// synthetic terrain with Sun shadows, at the sizes asked, side by side in
// one run; the predicted-view pipeline (full renders and time-warped
// frames between them, BenchRenderOptions::pipeline_*); and the latency of
// the LSOS 32 x 32 line-of-sight query.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace selene::bench {

struct BenchRenderOptions {
  std::vector<std::pair<int, int>> sizes{{1280, 720}, {640, 480}};
  int frames = 60;
  int los_queries = 200;
  bool soft_shadows = false;
  bool shadows = true;
  bool depth_prepass = false;
  bool auto_exposure = false;   // meter every frame (its radiance read back)
  double lod_tolerance_px = 0;  // 0: the renderer's default
  int64_t triangle_budget = 0;  // 0: the renderer's default
  double rock_range_m = -1;     // < 0: the renderer's default
  std::string reflectance = "hapke";
  // The predicted-view pipeline (time_warp.h) at this size (0 x 0: none):
  // full renders with depth as fast as they come, each displayed frame the
  // newest of them warped to the newest pose and JPEG-encoded, beside the
  // full render's own rate; and the warp's SSIM against a full render at
  // the warped pose.
  int pipeline_width = 1280, pipeline_height = 720;
  double pipeline_seconds = 6;  // the real-time run (two threads, wall clock)
  double display_hz = 30;
  int warp_samples = 6;          // poses whose warps are compared with full renders
  double source_scale = 1;       // full renders at this fraction of the size, warped up to it
};

nlohmann::json BenchRender(const BenchRenderOptions& options);

}  // namespace selene::bench
