// `selene bench predict`: the predictive display's accuracy. A scripted
// operator drives the multibody rover (soil contact) over rough synthetic
// terrain through the Earth–Moon link; at every command the predictor says
// where the rover will be when that command arrives; the figures compare
// those poses with the rover's true poses at those moments (RMS, p95, max
// of position and heading error), beside the error of showing the newest
// delayed telemetry unpredicted. And the views themselves: at `frames`
// moments spread over the drive the mast camera is rendered from the
// predicted pose, from the true pose at that instant and from the true pose
// the newest telemetry showed (what the delayed real view shows), and the
// predicted and delayed views are compared with the truth (SSIM, horizon
// angle; selene/render/image_metrics.h).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace selene::bench {

struct BenchPredictOptions {
  double minutes = 10;
  double speed_m_s = 1.0;
  double round_trip_s = 2.56;
  double jitter_s = 0.0;
  double telemetry_hz = 10;
  double command_hz = 10;
  uint64_t seed = 1;
  bool rough = true;  // false: flat ground
  int frames = 24;    // rendered comparisons (0: none)
  int frame_width = 320, frame_height = 240;
  std::string frames_dir;  // non-empty: each comparison's three views as PNG there
};

nlohmann::json BenchPredict(const BenchPredictOptions& options);

}  // namespace selene::bench
