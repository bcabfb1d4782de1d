// `selene bench render`: frame rate of a rover's mast-camera view over rough
// synthetic terrain with Sun shadows, at the sizes asked, side by side in
// one run; and the latency of the LSOS 32 x 32 line-of-sight query.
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
};

nlohmann::json BenchRender(const BenchRenderOptions& options);

}  // namespace selene::bench
