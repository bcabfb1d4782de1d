// The soil's deformation over the terrain: a sparse map of ruts that the
// wheels write and read (multi-pass terramechanics), beside the height
// tiles. Cells of cell_m x cell_m keyed by position (x east, y north,
// metres, the terrain's frame) hold the rut's depth below the undisturbed
// surface and the largest normal stress the soil there has carried (the
// compaction state of Wong's repetitive-loading model, see
// selene/vehicle/soil_contact.h). Ground never written is virgin.
//
// Memory is bounded: cells live in square blocks of block_cells x
// block_cells, and the blocks in an LRU under a byte budget; writing a new
// block past the budget evicts the least recently written one (its ground
// is virgin again), so a long traverse keeps the ruts of its last stretch.
// Reserve refuses (selene::Error naming deformation.budget_bytes) a window
// the budget cannot hold at once. Not thread-safe: one owner thread (the
// physics); the renderer takes a copy (RutDepths).
#pragma once

#include <cstdint>
#include <list>
#include <unordered_map>
#include <vector>

namespace selene::terrain {

struct SoilDeformation {
  float rut_depth_m = 0;      // below the undisturbed surface
  float max_pressure_pa = 0;  // the largest normal stress carried
};

struct DeformationLayerParams {
  double cell_m = 0.05;
  int block_cells = 32;               // cells per block side
  int64_t budget_bytes = 16 << 20;    // 16 MiB: about 2000 blocks, 5000 m^2 of ruts at 5 cm
};

struct DeformationLayerStats {
  int64_t blocks = 0, bytes = 0, peak_bytes = 0, evictions = 0, writes = 0;
};

class DeformationLayer {
 public:
  // Throws selene::Error naming the parameter (deformation.cell_m,
  // deformation.block_cells, deformation.budget_bytes) when it is out of
  // range or the budget holds less than one block.
  explicit DeformationLayer(const DeformationLayerParams& params = {});

  const DeformationLayerParams& params() const { return p_; }
  const DeformationLayerStats& stats() const { return stats_; }
  int64_t BlockBytes() const;

  // The state of the cell holding (x, y); zeros on virgin ground.
  SoilDeformation At(double x, double y) const;
  // Deepens and compacts the cell holding (x, y): each field becomes the
  // larger of the stored and the given value (soil pressed stays pressed).
  void Press(double x, double y, double depth_m, double pressure_pa);
  // Presses the cells along a segment across a wheel, from (x0, y0) to
  // (x1, y1), about one cell apart.
  void PressLine(double x0, double y0, double x1, double y1, double depth_m, double pressure_pa);

  // Throws (naming deformation.budget_bytes) unless the blocks within
  // radius_m of (x, y) fit the budget together.
  void Reserve(double x, double y, double radius_m) const;

  // Rut depths on the cell grid (the renderer's ruts): nx * ny cells, row
  // major from the cell holding (x0, y0) east then north; 0 on virgin ground.
  std::vector<float> RutDepths(double x0, double y0, int nx, int ny) const;
  // The cell centre of the cell holding (x, y).
  double CellCentre(double v) const;

  void Clear();

 private:
  struct Block {
    std::vector<SoilDeformation> cells;
    std::list<uint64_t>::iterator lru;
  };
  static uint64_t Key(int64_t bx, int64_t by) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(bx)) << 32) | static_cast<uint32_t>(by);
  }
  int64_t CellIndex(double v) const;
  int64_t BlockOf(int64_t cell) const;

  DeformationLayerParams p_;
  std::unordered_map<uint64_t, Block> blocks_;
  std::list<uint64_t> lru_;  // front: most recently written
  DeformationLayerStats stats_;
};

}  // namespace selene::terrain
