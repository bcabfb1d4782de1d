// `selene render SCENARIO --time T --pose x,y,yaw --out FILE`: one frame of
// a scenario's camera (its scene: selene/render/scene.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace selene::cli {

struct RenderOptions {
  std::filesystem::path scenario;
  std::vector<std::string> overrides;  // --set key=value
  std::string time = "0";              // seconds after the scenario's epoch, or an ISO 8601 UTC instant
  std::optional<Eigen::Vector3d> pose;  // x, y (m), yaw (deg); default: the scenario's start, heading east
  std::string camera;                  // mast, chase or free; empty: the scenario's render.camera
  std::optional<Eigen::Vector3d> eye, target;  // free camera
  std::optional<std::pair<int, int>> size;     // --size WxH
  std::filesystem::path out = "frame.png";
  std::filesystem::path radiance_out;  // .tiff of linear radiance; empty: none
  bool json = false;
};

int RenderFrame(const RenderOptions& options);

}  // namespace selene::cli
