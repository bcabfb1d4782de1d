// `selene bench render`: frame rate of a rover's mast-camera view over rough
// synthetic terrain with Sun shadows, at the sizes asked, side by side in
// one run; and the latency of the LSOS 32 x 32 line-of-sight query.
#pragma once

#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace selene::cli {

nlohmann::json BenchRender(const std::vector<std::pair<int, int>>& sizes, int frames, int los_queries,
                           bool soft_shadows);

}  // namespace selene::cli
