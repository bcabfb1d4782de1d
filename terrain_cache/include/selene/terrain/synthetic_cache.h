// Synthetic terrain on disk: a generated terrain written as a GeoTIFF and/or
// a tile cache centred on its site, and the content-addressed cache of
// generated terrains that scenarios name by their parameters
// (terrain.synthetic.*): generated once into a folder keyed by a hash of
// every parameter that shapes the heights, and reused by every later run,
// render or drive with the same parameters. Generation is deterministic
// from the seed (synthetic.h), so a clean clone gets the same terrain with
// no manual step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "selene/terrain/synthetic.h"

namespace selene::terrain {

// Where a synthetic terrain sits: the site of its local frame on a sphere.
struct SyntheticSite {
  double lat_deg = 0.0, lon_deg = 0.0;
  double body_radius_m = 1737400.0;  // IAU Moon 2000
};

struct SyntheticOutputs {
  std::filesystem::path geotiff;  // empty: none
  std::filesystem::path cache;    // empty: none
  int tile_size = 256;
};

// Generates p, centres the grid on the site (origin at the grid's centre)
// and writes the outputs, with the crater and rock lists as CSV beside each.
// Returns a one-line summary. Throws selene::Error naming what failed.
std::string WriteSyntheticTerrain(const SyntheticParams& p, const SyntheticSite& site, const SyntheticOutputs& out);

// The folder of generated caches: root/terrain when root is given, else
// $SELENE_CACHE_DIR/terrain, else $XDG_CACHE_HOME/selene/terrain, else
// $HOME/.cache/selene/terrain.
std::filesystem::path SyntheticCacheRoot(const std::filesystem::path& root);

// The canonical text of what shapes the terrain (every SyntheticParams
// field, the site, the sphere, the tile size, the generator's version) and
// its 64-bit FNV-1a hash.
std::string SyntheticKeyText(const SyntheticParams& p, const SyntheticSite& site);
uint64_t SyntheticKeyHash(const std::string& key_text);

// The cache of p at site under SyntheticCacheRoot(root), generated when
// missing (into a temporary folder renamed into place, so parallel runs
// never read a half-written cache). Throws selene::Error when it cannot be
// written or a different terrain holds the same hash.
std::filesystem::path EnsureSyntheticCache(const SyntheticParams& p, const SyntheticSite& site,
                                           const std::filesystem::path& root);

}  // namespace selene::terrain
