// Synthetic terrain named by scenario keys (terrain.synthetic.*): generated
// once into a cache folder keyed by a hash of every parameter that shapes
// it, and reused by every later run with the same parameters. Generation is
// deterministic from the seed (terrain/synthetic.h), so a clean clone gets
// the same terrain with no manual step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "selene/vehicle/mission_params.h"

namespace selene::cli {

// The folder of generated caches: root when given, else $SELENE_CACHE_DIR,
// else $XDG_CACHE_HOME/selene, else $HOME/.cache/selene; then "terrain".
std::filesystem::path SyntheticCacheRoot(const std::filesystem::path& root);

// The canonical text of what shapes the terrain (every SyntheticParams
// field, the site, the sphere and the tile size) and its 64-bit FNV-1a hash.
std::string SyntheticKeyText(const vehicle::MissionParams& p);
uint64_t SyntheticKeyHash(const std::string& key_text);

// The cache for p's synthetic terrain, generated when missing (into a
// temporary folder renamed into place, so that parallel runs never read a
// half-written cache). Throws selene::Error when it cannot be written.
std::filesystem::path EnsureSyntheticCache(const vehicle::MissionParams& p);

}  // namespace selene::cli
