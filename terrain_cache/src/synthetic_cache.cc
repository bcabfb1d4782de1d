#include "selene/terrain/synthetic_cache.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <mutex>
#include <system_error>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/runtime/log.h"
#include "selene/terrain/dem.h"
#include "selene/terrain/tile_cache.h"

namespace selene::terrain {
namespace {
// Bump when the generator or the cache layout changes what a key produces.
constexpr int kSyntheticCacheVersion = 1;
constexpr int kCacheTileSize = 256;
}  // namespace

std::string WriteSyntheticTerrain(const SyntheticParams& p, const SyntheticSite& site, const SyntheticOutputs& out) {
  SELENE_THROW_UNLESS(!out.geotiff.empty() || !out.cache.empty(), "terrain synth: give --out FILE.tif and/or --cache DIR");
  const SyntheticTerrain t = GenerateSynthetic(p);
  // centre the grid on the site
  GridGeometry g = t.grid.geometry();
  const double ox = -0.5 * g.size_x(), oy = -0.5 * g.size_y();
  g.origin_x += ox;
  g.origin_y += oy;
  HeightGrid placed(g);
  std::copy_n(t.grid.data(), t.grid.size(), placed.data());
  std::copy_n(t.grid.flags_data(), t.grid.size(), placed.flags_data());
  const std::string wkt = LocalFrameWkt(site.lat_deg, site.lon_deg, site.body_radius_m);
  std::string summary = fmt::format("synthetic terrain {}x{} posts of {} m, seed {}: {} craters, {} rocks", g.width,
                                    g.height, g.spacing_x, p.seed, t.craters.size(), t.rocks.size());
  const auto write_lists = [&](const std::filesystem::path& base) {
    std::ofstream craters(base.string() + ".craters.csv");
    craters << "x_m,y_m,diameter_m,depth_m,rim_height_m,class\n";
    for (const auto& c : t.craters)
      craters << fmt::format("{},{},{},{},{},{}\n", c.x + ox, c.y + oy, c.diameter, c.depth, c.rim_height,
                             CraterClassName(c.cls));
    std::ofstream rocks(base.string() + ".rocks.csv");
    rocks << "x_m,y_m,diameter_m,height_m\n";
    for (const auto& r : t.rocks) rocks << fmt::format("{},{},{},{}\n", r.x + ox, r.y + oy, r.diameter, r.height);
    craters.flush();
    rocks.flush();
    SELENE_THROW_UNLESS(static_cast<bool>(craters) && static_cast<bool>(rocks),
                        "{}: cannot write the crater and rock lists", base.string());
  };
  if (!out.geotiff.empty()) {
    WriteGeoTiff(placed, wkt, out.geotiff);
    write_lists(out.geotiff);
    summary += "; " + out.geotiff.string();
  }
  if (!out.cache.empty()) {
    CacheIndex meta;
    meta.crs_wkt = wkt;
    meta.source = fmt::format("synthetic: seed {}, H {}, {} x {} m", p.seed, p.hurst, g.size_x(), g.size_y());
    meta.synthetic = true;
    WriteCache(placed, meta, out.cache, out.tile_size);
    write_lists(out.cache / "terrain");
    summary += "; cache " + out.cache.string();
  }
  return summary;
}

std::filesystem::path SyntheticCacheRoot(const std::filesystem::path& root) {
  if (!root.empty()) return root / "terrain";
  if (const char* d = std::getenv("SELENE_CACHE_DIR"); d && *d) return std::filesystem::path(d) / "terrain";
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return std::filesystem::path(d) / "selene" / "terrain";
  const char* home = std::getenv("HOME");
  SELENE_THROW_UNLESS(home && *home,
                      "terrain.synthetic: no cache folder (set terrain.synthetic.cache_root, SELENE_CACHE_DIR or HOME)");
  return std::filesystem::path(home) / ".cache" / "selene" / "terrain";
}

std::string SyntheticKeyText(const SyntheticParams& p, const SyntheticSite& s) {
  // {:.17g} prints every double exactly, so equal text means equal inputs
  return fmt::format(
      "version {}\ntile_size {}\nsite {:.17g} {:.17g}\nbody_radius_m {:.17g}\nsize {}\nspacing_m {:.17g}\nseed {}\n"
      "hurst {:.17g}\nfbm_rms_m {:.17g}\ncrater_density_c {:.17g}\ncrater_b {:.17g}\ncrater_diameter_m {:.17g} "
      "{:.17g}\ncrater_fractions {:.17g} {:.17g} {:.17g}\nrocks {} {:.17g} {:.17g} {:.17g}\nlava_flow {} {:.17g} "
      "{:.17g} {:.17g} {:.17g} {:.17g}\n",
      kSyntheticCacheVersion, kCacheTileSize, s.lat_deg, s.lon_deg, s.body_radius_m, p.size, p.spacing_m, p.seed,
      p.hurst, p.fbm_rms_m, p.crater_density_c, p.crater_b, p.crater_min_diameter_m, p.crater_max_diameter_m,
      p.crater_fresh_fraction, p.crater_young_fraction, p.crater_mature_fraction, p.rocks, p.rock_density_scale,
      p.rock_max_height_m, p.rock_diameter_to_height, p.lava_flow, p.lava_flow_height_m, p.lava_flow_edge_slope_deg,
      p.lava_flow_azimuth_deg, p.lava_flow_x_fraction, p.lava_flow_y_fraction);
}

uint64_t SyntheticKeyHash(const std::string& text) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::filesystem::path EnsureSyntheticCache(const SyntheticParams& p, const SyntheticSite& site,
                                           const std::filesystem::path& cache_root) {
  namespace fs = std::filesystem;
  // threads of one process (a drive's render threads open the terrain too)
  // take turns: the second finds the first's cache complete
  static std::mutex one_at_a_time;
  const std::lock_guard<std::mutex> lock(one_at_a_time);
  const std::string key = SyntheticKeyText(p, site);
  const fs::path root = SyntheticCacheRoot(cache_root);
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
  // a folder of this process's own: other processes may generate the same
  // key at the same time; the first rename wins
  const fs::path tmp = root / fmt::format(".synth-{:016x}.{}.tmp", SyntheticKeyHash(key), ::getpid());
  fs::remove_all(tmp, ec);
  log::Info("terrain.synthetic: generating {} posts of {} m (seed {}) into {}", p.size, p.spacing_m, p.seed,
            dir.string());
  std::string summary = WriteSyntheticTerrain(p, site, SyntheticOutputs{{}, tmp, kCacheTileSize});
  // the log names the cache where it will stay, not the folder it is made in
  if (const size_t at = summary.find(tmp.string()); at != std::string::npos)
    summary.replace(at, tmp.string().size(), dir.string());
  log::Info("{}", summary);
  {
    std::ofstream out(tmp / "synthetic_key.txt");
    out << key;
    out.flush();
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

}  // namespace selene::terrain
