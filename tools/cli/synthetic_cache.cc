#include "cli/synthetic_cache.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "cli/terrain_command.h"
#include "selene/runtime/check.h"
#include "selene/runtime/log.h"
#include "selene/terrain/tile_cache.h"

namespace selene::cli {
namespace {
// Bump when the generator or the cache layout changes what a key produces.
constexpr int kSyntheticCacheVersion = 1;
constexpr int kTileSize = 256;
}  // namespace

std::filesystem::path SyntheticCacheRoot(const std::filesystem::path& root) {
  if (!root.empty()) return root / "terrain";
  if (const char* d = std::getenv("SELENE_CACHE_DIR"); d && *d) return std::filesystem::path(d) / "terrain";
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return std::filesystem::path(d) / "selene" / "terrain";
  const char* home = std::getenv("HOME");
  SELENE_THROW_UNLESS(home && *home,
                      "terrain.synthetic: no cache folder (set terrain.synthetic.cache_root, SELENE_CACHE_DIR or HOME)");
  return std::filesystem::path(home) / ".cache" / "selene" / "terrain";
}

std::string SyntheticKeyText(const vehicle::MissionParams& m) {
  const terrain::SyntheticParams& p = m.synthetic_params;
  // {:.17g} prints every double exactly, so equal text means equal inputs
  return fmt::format(
      "version {}\ntile_size {}\nsite {:.17g} {:.17g}\nbody_radius_m {:.17g}\nsize {}\nspacing_m {:.17g}\nseed {}\n"
      "hurst {:.17g}\nfbm_rms_m {:.17g}\ncrater_density_c {:.17g}\ncrater_b {:.17g}\ncrater_diameter_m {:.17g} "
      "{:.17g}\ncrater_fractions {:.17g} {:.17g} {:.17g}\nrocks {} {:.17g} {:.17g} {:.17g}\nlava_flow {} {:.17g} "
      "{:.17g} {:.17g} {:.17g} {:.17g}\n",
      kSyntheticCacheVersion, kTileSize, m.site_lat_deg, m.site_lon_deg, m.body_radius_m, p.size,
      p.spacing_m, p.seed, p.hurst, p.fbm_rms_m, p.crater_density_c, p.crater_b, p.crater_min_diameter_m,
      p.crater_max_diameter_m, p.crater_fresh_fraction, p.crater_young_fraction, p.crater_mature_fraction, p.rocks,
      p.rock_density_scale, p.rock_max_height_m, p.rock_diameter_to_height, p.lava_flow, p.lava_flow_height_m,
      p.lava_flow_edge_slope_deg, p.lava_flow_azimuth_deg, p.lava_flow_x_fraction, p.lava_flow_y_fraction);
}

uint64_t SyntheticKeyHash(const std::string& text) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::filesystem::path EnsureSyntheticCache(const vehicle::MissionParams& m) {
  namespace fs = std::filesystem;
  const std::string key = SyntheticKeyText(m);
  const fs::path root = SyntheticCacheRoot(m.synthetic_cache_root);
  const fs::path dir = root / fmt::format("synth-{:016x}", SyntheticKeyHash(key));
  // a cache is complete once its key file is there (written last)
  const auto complete = [&](const fs::path& d) {
    std::ifstream in(d / "synthetic_key.txt");
    if (!in) return false;
    const std::string have((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    SELENE_THROW_UNLESS(have == key, "{}: a cached terrain with another key under the same hash; remove the folder",
                        d.string());
    return true;
  };
  if (complete(dir)) return dir;
  std::error_code ec;
  fs::create_directories(root, ec);
  SELENE_THROW_UNLESS(!ec, "terrain.synthetic: cannot create the cache folder {} ({})", root.string(), ec.message());
  const fs::path tmp = root / fmt::format(".synth-{:016x}.{}.tmp", SyntheticKeyHash(key), ::getpid());
  fs::remove_all(tmp, ec);
  log::Info("terrain.synthetic: generating {} posts of {} m (seed {}) into {}", m.synthetic_params.size,
            m.synthetic_params.spacing_m, m.synthetic_params.seed, dir.string());
  TerrainSynthOptions o;
  o.params = m.synthetic_params;
  o.site_lat_deg = m.site_lat_deg;
  o.site_lon_deg = m.site_lon_deg;
  o.body_radius_m = m.body_radius_m;
  o.cache = tmp;
  o.tile_size = kTileSize;
  log::Info("{}", TerrainSynth(o));
  {
    std::ofstream out(tmp / "synthetic_key.txt");
    out << key;
    SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: cannot write the key", (tmp / "synthetic_key.txt").string());
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    // another run generated the same terrain meanwhile: use its copy
    fs::remove_all(tmp);
    SELENE_THROW_UNLESS(complete(dir), "terrain.synthetic: cannot move {} to {} ({})", tmp.string(), dir.string(),
                        ec.message());
  }
  return dir;
}

}  // namespace selene::cli
