// `selene bench rover`: batch real-time factor of one multibody rover
// driving straight over rough synthetic terrain, one thread.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace selene::cli {

nlohmann::json BenchRover(const std::string& vehicle_file, double step_s, double distance_m, int repeats);

}  // namespace selene::cli
