// `selene bench rover`: batch real-time factor of one multibody rover
// driving straight over rough synthetic terrain with rocks, one thread, the
// complete model (body collisions with the terrain window and the small
// rocks), with the rigid contact and the wheel-soil model (lunar_classic)
// side by side.
//
// `selene bench soil`: the soil model's own figures -- cost per wheel-step
// beside the rigid contact's, rolling resistance of the LER on flat soil at
// 1 m/s as a fraction of its weight (the LSOS consumer's parameter), and
// the grade at which the LER stalls on each lunar set.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace selene::bench {

// contact: "rigid", "soil" or "both".
nlohmann::json BenchRover(const std::string& vehicle_file, double step_s, double distance_m, int repeats,
                          const std::string& contact);

nlohmann::json BenchSoil(const std::string& vehicle_file, int repeats);

}  // namespace selene::bench
