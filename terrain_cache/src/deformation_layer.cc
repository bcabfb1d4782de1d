#include "selene/terrain/deformation_layer.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::terrain {

DeformationLayer::DeformationLayer(const DeformationLayerParams& params) : p_(params) {
  SELENE_THROW_UNLESS(std::isfinite(p_.cell_m) && p_.cell_m >= 1e-3 && p_.cell_m <= 10,
                      "deformation.cell_m {} must lie in [0.001, 10] m", p_.cell_m);
  SELENE_THROW_UNLESS(p_.block_cells >= 1 && p_.block_cells <= 1024, "deformation.block_cells {} must lie in [1, 1024]",
                      p_.block_cells);
  SELENE_THROW_UNLESS(p_.budget_bytes >= BlockBytes(),
                      "deformation.budget_bytes {} holds no block of {} x {} cells ({} bytes)", p_.budget_bytes,
                      p_.block_cells, p_.block_cells, BlockBytes());
}

int64_t DeformationLayer::BlockBytes() const {
  return static_cast<int64_t>(p_.block_cells) * p_.block_cells * static_cast<int64_t>(sizeof(SoilDeformation));
}

int64_t DeformationLayer::CellIndex(double v) const { return static_cast<int64_t>(std::floor(v / p_.cell_m)); }

int64_t DeformationLayer::BlockOf(int64_t cell) const {
  const int64_t b = p_.block_cells;
  return cell >= 0 ? cell / b : -((-cell + b - 1) / b);
}

double DeformationLayer::CellCentre(double v) const { return (static_cast<double>(CellIndex(v)) + 0.5) * p_.cell_m; }

SoilDeformation DeformationLayer::At(double x, double y) const {
  const int64_t ix = CellIndex(x), iy = CellIndex(y);
  const int64_t bx = BlockOf(ix), by = BlockOf(iy);
  const auto it = blocks_.find(Key(bx, by));
  if (it == blocks_.end()) return {};
  const int64_t b = p_.block_cells;
  return it->second.cells[static_cast<size_t>((iy - by * b) * b + (ix - bx * b))];
}

void DeformationLayer::Press(double x, double y, double depth_m, double pressure_pa) {
  if (!(depth_m > 0) && !(pressure_pa > 0)) return;
  const int64_t ix = CellIndex(x), iy = CellIndex(y);
  const int64_t bx = BlockOf(ix), by = BlockOf(iy);
  const uint64_t key = Key(bx, by);
  auto it = blocks_.find(key);
  if (it == blocks_.end()) {
    while (stats_.bytes + BlockBytes() > p_.budget_bytes && !lru_.empty()) {
      blocks_.erase(lru_.back());
      lru_.pop_back();
      stats_.bytes -= BlockBytes();
      --stats_.blocks;
      ++stats_.evictions;
    }
    lru_.push_front(key);
    Block block;
    block.cells.resize(static_cast<size_t>(p_.block_cells) * p_.block_cells);
    block.lru = lru_.begin();
    it = blocks_.emplace(key, std::move(block)).first;
    stats_.bytes += BlockBytes();
    ++stats_.blocks;
    stats_.peak_bytes = std::max(stats_.peak_bytes, stats_.bytes);
  } else if (it->second.lru != lru_.begin()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
  }
  const int64_t b = p_.block_cells;
  SoilDeformation& c = it->second.cells[static_cast<size_t>((iy - by * b) * b + (ix - bx * b))];
  c.rut_depth_m = std::max(c.rut_depth_m, static_cast<float>(std::max(0.0, depth_m)));
  c.max_pressure_pa = std::max(c.max_pressure_pa, static_cast<float>(std::max(0.0, pressure_pa)));
  ++stats_.writes;
}

void DeformationLayer::PressLine(double x0, double y0, double x1, double y1, double depth_m, double pressure_pa) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  const int n = 1 + static_cast<int>(std::ceil(length / p_.cell_m));
  for (int k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    Press(x0 + t * (x1 - x0), y0 + t * (y1 - y0), depth_m, pressure_pa);
  }
}

void DeformationLayer::Reserve(double x, double y, double radius_m) const {
  const int64_t b0x = BlockOf(CellIndex(x - radius_m)), b1x = BlockOf(CellIndex(x + radius_m));
  const int64_t b0y = BlockOf(CellIndex(y - radius_m)), b1y = BlockOf(CellIndex(y + radius_m));
  const double need = static_cast<double>(b1x - b0x + 1) * static_cast<double>(b1y - b0y + 1) * BlockBytes();
  SELENE_THROW_UNLESS(need <= static_cast<double>(p_.budget_bytes),
                      "deformation.budget_bytes {} cannot hold the ruts within {} m of a wheel ({} bytes of blocks "
                      "of {} cells of {} m)",
                      p_.budget_bytes, radius_m, need, p_.block_cells, p_.cell_m);
}

std::vector<float> DeformationLayer::RutDepths(double x0, double y0, int nx, int ny) const {
  SELENE_THROW_UNLESS(nx >= 0 && ny >= 0, "rut window {} x {} cells must not be negative", nx, ny);
  std::vector<float> out(static_cast<size_t>(nx) * static_cast<size_t>(ny), 0.0f);
  const int64_t ix0 = CellIndex(x0), iy0 = CellIndex(y0), b = p_.block_cells;
  for (int j = 0; j < ny; ++j) {
    const int64_t iy = iy0 + j, by = BlockOf(iy);
    for (int i = 0; i < nx; ++i) {
      const int64_t ix = ix0 + i, bx = BlockOf(ix);
      const auto it = blocks_.find(Key(bx, by));
      if (it == blocks_.end()) continue;
      out[static_cast<size_t>(j) * nx + i] = it->second.cells[static_cast<size_t>((iy - by * b) * b + (ix - bx * b))].rut_depth_m;
    }
  }
  return out;
}

void DeformationLayer::Clear() {
  blocks_.clear();
  lru_.clear();
  stats_.blocks = stats_.bytes = 0;
}

}  // namespace selene::terrain
