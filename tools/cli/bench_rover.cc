#include "cli/bench_rover.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <vector>

#include "selene/runtime/check.h"
#include "selene/terrain/synthetic.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::cli {

nlohmann::json BenchRover(const std::string& vehicle_file, double step_s, double distance_m, int repeats) {
  SELENE_THROW_UNLESS(distance_m > 0 && distance_m <= 1000, "--distance {}: expected 0 < d <= 1000 m", distance_m);
  SELENE_THROW_UNLESS(repeats >= 1 && repeats <= 99, "--repeats {}: expected 1..99", repeats);
  // rough ground: fBm and small craters (no rocks: rigid contact)
  terrain::SyntheticParams sp;
  sp.size = static_cast<int>(std::min(8192.0, (distance_m + 60) / 0.5));
  sp.spacing_m = 0.5;
  sp.seed = 3;
  sp.fbm_rms_m = 0.3;
  sp.crater_density_c = 0.01;
  sp.crater_max_diameter_m = 10;
  sp.rocks = false;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  const auto dir = std::filesystem::temp_directory_path() / "selene_bench_rover";
  terrain::WriteCache(t.grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 256LL << 20);
  terrain::TerrainQuery q(&cache);
  const vehicle::VehicleDescription v = vehicle::LoadVehicle(vehicle_file);
  const double y0 = 0.5 * t.grid.geometry().size_y();
  std::vector<double> rtf;
  double sim_s = 0;
  for (int r = 0; r < repeats; ++r) {
    vehicle::MultibodyRoverOptions o;
    if (step_s > 0) o.step_s = step_s;
    o.start = {20, y0, *q.Height(20, y0)};
    vehicle::MultibodyRover rover(v, o, vehicle::RigidContacts(vehicle::TerrainGround(&q)));
    const vehicle::VelocityControllerParams cp = vehicle::ControllerParamsFor(rover);
    vehicle::VelocityControllerState cs;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; rover.state().position.x() < 20 + distance_m && k * o.step_s < 10 * distance_m; ++k) {
      vehicle::VelocityControllerOutput out;
      vehicle::StepVelocityController(cp, {1.0, 0.0}, o.step_s, &cs, &out);
      rover.Step({out.steer, out.wheel_speed, -1});
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim_s = rover.state().time_s;
    rtf.push_back(sim_s / wall);
    step_s = o.step_s;
  }
  std::sort(rtf.begin(), rtf.end());
  return {{"vehicle", v.name},          {"step_s", step_s},          {"distance_m", distance_m},
          {"sim_time_s", sim_s},        {"repeats", repeats},        {"real_time_factor_median", rtf[rtf.size() / 2]},
          {"real_time_factor_min", rtf.front()}, {"real_time_factor_max", rtf.back()}};
}

}  // namespace selene::cli
