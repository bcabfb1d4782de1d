#include "selene/render/terrain_mesh.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::render {

namespace {

struct Source {
  const terrain::HeightGrid* grid;
  double exaggeration;
  bool Valid(int i, int j) const {
    return i >= 0 && j >= 0 && i < grid->width() && j < grid->height() && grid->valid(i, j);
  }
  double Z(int i, int j) const {
    i = std::clamp(i, 0, grid->width() - 1);
    j = std::clamp(j, 0, grid->height() - 1);
    return grid->valid(i, j) ? grid->z(i, j) * exaggeration : 0.0;
  }
  Eigen::Vector3d Normal(int i, int j) const {
    const auto& g = grid->geometry();
    auto z_or = [&](int a, int b, double fallback) { return Valid(a, b) ? Z(a, b) : fallback; };
    const double z0 = Z(i, j);
    const double dzdx = (z_or(i + 1, j, z0) - z_or(i - 1, j, z0)) / ((Valid(i + 1, j) + Valid(i - 1, j)) * g.spacing_x + 1e-300);
    const double dzdy = (z_or(i, j + 1, z0) - z_or(i, j - 1, z0)) / ((Valid(i, j + 1) + Valid(i, j - 1)) * g.spacing_y + 1e-300);
    return Eigen::Vector3d(-dzdx, -dzdy, 1).normalized();
  }
};

}  // namespace

ChunkedTerrain::ChunkedTerrain(const terrain::HeightGrid& grid, const TerrainMeshOptions& o,
                               const Eigen::Vector3d& origin)
    : origin_(origin) {
  const int N = o.chunk_quads;
  SELENE_THROW_UNLESS(N == 16 || N == 32 || N == 64 || N == 128, "terrain chunk size {} cells: expected 16, 32, 64 or 128",
                      N);
  SELENE_THROW_UNLESS(grid.width() >= 2 && grid.height() >= 2, "terrain grid {}x{} posts: need at least 2x2",
                      grid.width(), grid.height());
  SELENE_THROW_UNLESS(o.vertical_exaggeration > 0 && o.vertical_exaggeration <= 100,
                      "vertical exaggeration {} must lie in (0, 100]", o.vertical_exaggeration);
  const Source src{&grid, o.vertical_exaggeration};
  const auto& g = grid.geometry();
  const int W = grid.width(), H = grid.height();
  const int ncx = (W - 2) / N + 1, ncy = (H - 2) / N + 1;
  const int V = N + 1;
  const int verts_per_chunk = V * V + 4 * V;
  levels_ = 1;
  while (levels_ < kMaxLevels && (N >> levels_) >= 2) ++levels_;  // coarsest: 2 cells a side
  const int blocks = N / kBlockQuads;
  grid_w_ = W;
  grid_h_ = H;
  geometry_ = g;
  post_normals_.resize(static_cast<size_t>(W) * H * 2);
  for (int j = 0; j < H; ++j) {
    for (int i = 0; i < W; ++i) {
      const Eigen::Vector3d n = src.Valid(i, j) ? src.Normal(i, j) : Eigen::Vector3d::Zero();
      post_normals_[2 * (static_cast<size_t>(j) * W + i)] = static_cast<float>(n.x());
      post_normals_[2 * (static_cast<size_t>(j) * W + i) + 1] = static_cast<float>(n.y());
    }
  }

  auto skirt_index = [&](int edge, int k) { return static_cast<uint32_t>(V * V + edge * V + k); };
  // chunk-local post (a, b) -> global (i0 + a, j0 + b)
  auto build = [&](const Source& sr, int i0, int j0, int level, Chunk* c) {
    const int s = 1 << level;
    Range r;
    r.first = static_cast<uint32_t>(indices_.size());
    auto cell = [&](int a, int b) {
      if (!(sr.Valid(i0 + a, j0 + b) && sr.Valid(i0 + a + s, j0 + b) && sr.Valid(i0 + a, j0 + b + s) &&
            sr.Valid(i0 + a + s, j0 + b + s)))
        return;
      const uint32_t p00 = b * V + a, p10 = b * V + a + s, p01 = (b + s) * V + a, p11 = (b + s) * V + a + s;
      indices_.insert(indices_.end(), {p00, p10, p11, p00, p11, p01});
    };
    if (level == 0) {
      for (int bj = 0; bj < blocks; ++bj) {
        for (int bi = 0; bi < blocks; ++bi) {
          Range br;
          br.first = static_cast<uint32_t>(indices_.size());
          for (int b = bj * kBlockQuads; b < (bj + 1) * kBlockQuads; ++b)
            for (int a = bi * kBlockQuads; a < (bi + 1) * kBlockQuads; ++a) cell(a, b);
          br.count = static_cast<uint32_t>(indices_.size()) - br.first;
          c->block_range.push_back(br);
        }
      }
    } else {
      for (int b = 0; b < N; b += s)
        for (int a = 0; a < N; a += s) cell(a, b);
    }
    // skirts along the four edges: south (b = 0), north (b = N), west (a = 0), east (a = N)
    for (int edge = 0; edge < 4; ++edge) {
      for (int k = 0; k + s <= N; k += s) {
        const int a0 = edge < 2 ? k : (edge == 2 ? 0 : N), b0 = edge < 2 ? (edge == 0 ? 0 : N) : k;
        const int a1 = edge < 2 ? k + s : a0, b1 = edge < 2 ? b0 : k + s;
        if (!sr.Valid(i0 + a0, j0 + b0) || !sr.Valid(i0 + a1, j0 + b1)) continue;
        const uint32_t p = b0 * V + a0, q = b1 * V + a1, sp = skirt_index(edge, k), sq = skirt_index(edge, k + s);
        indices_.insert(indices_.end(), {p, q, sq, p, sq, sp});
      }
    }
    r.count = static_cast<uint32_t>(indices_.size()) - r.first;
    return r;
  };

  // one shared index set for every full chunk without missing posts
  Chunk shared;
  std::array<Range, kMaxLevels> shared_range{};
  const bool any_full = W - 1 >= N && H - 1 >= N;
  if (any_full) {
    // a template: indices depend only on the pattern of valid posts, so
    // build them against a virtual all-valid chunk
    terrain::HeightGrid flat(terrain::GridGeometry{V, V, 1, 1, 0, 0});
    for (int j = 0; j < V; ++j)
      for (int i = 0; i < V; ++i) flat.Set(i, j, 0);
    const Source all_valid{&flat, 1};
    for (int l = 0; l < levels_; ++l) shared_range[l] = build(all_valid, 0, 0, l, &shared);
  }

  vertices_.reserve(static_cast<size_t>(ncx) * ncy * verts_per_chunk * 6);
  bounds_.setEmpty();
  for (int cj = 0; cj < ncy; ++cj) {
    for (int ci = 0; ci < ncx; ++ci) {
      Chunk c;
      c.ci = ci;
      c.cj = cj;
      c.base_vertex = static_cast<int32_t>(vertices_.size() / 6);
      const int i0 = ci * N, j0 = cj * N;
      const bool full = i0 + N <= W - 1 && j0 + N <= H - 1;
      bool all_valid = full;
      double zmin = 1e300, zmax = -1e300;
      for (int b = 0; b <= N; ++b) {
        for (int a = 0; a <= N; ++a) {
          if (!src.Valid(i0 + a, j0 + b)) {
            all_valid = false;
            continue;
          }
          zmin = std::min(zmin, src.Z(i0 + a, j0 + b));
          zmax = std::max(zmax, src.Z(i0 + a, j0 + b));
        }
      }
      if (zmin > zmax) zmin = zmax = 0;  // no valid post: an empty chunk
      // geometric error per level (full chunks; partial ones keep level 0)
      const int chunk_levels = full ? levels_ : 1;
      for (int l = 1; l < chunk_levels; ++l) {
        const int s = 1 << l;
        double e = 0;
        for (int b = 0; b <= N; ++b) {
          for (int a = 0; a <= N; ++a) {
            if (!src.Valid(i0 + a, j0 + b)) continue;
            const int a0 = std::min(a / s * s, N - s), b0 = std::min(b / s * s, N - s);
            const double u = static_cast<double>(a - a0) / s, v = static_cast<double>(b - b0) / s;
            const double zi = (1 - u) * (1 - v) * src.Z(i0 + a0, j0 + b0) + u * (1 - v) * src.Z(i0 + a0 + s, j0 + b0) +
                              (1 - u) * v * src.Z(i0 + a0, j0 + b0 + s) + u * v * src.Z(i0 + a0 + s, j0 + b0 + s);
            e = std::max(e, std::abs(zi - src.Z(i0 + a, j0 + b)));
          }
        }
        c.error[l] = std::max(e, c.error[l - 1]);
      }
      for (int l = chunk_levels; l < kMaxLevels; ++l) c.error[l] = 1e300;  // never chosen
      const double skirt = std::max(1.5 * c.error[chunk_levels - 1], 0.05);
      // vertices: the grid's posts, then the skirts
      auto put = [&](int a, int b, double dz) {
        const int i = std::min(i0 + a, W - 1), j = std::min(j0 + b, H - 1);
        const Eigen::Vector3d n = src.Valid(i, j) ? src.Normal(i, j) : Eigen::Vector3d::UnitZ();
        vertices_.insert(vertices_.end(),
                         {static_cast<float>(g.X(i) - origin.x()), static_cast<float>(g.Y(j) - origin.y()),
                          static_cast<float>(src.Z(i, j) - dz - origin.z()), static_cast<float>(n.x()),
                          static_cast<float>(n.y()), static_cast<float>(n.z())});
      };
      for (int b = 0; b <= N; ++b)
        for (int a = 0; a <= N; ++a) put(a, b, 0);
      for (int edge = 0; edge < 4; ++edge)
        for (int k = 0; k <= N; ++k)
          put(edge < 2 ? k : (edge == 2 ? 0 : N), edge < 2 ? (edge == 0 ? 0 : N) : k, skirt);
      const double x0 = g.X(i0) - origin.x(), y0 = g.Y(j0) - origin.y();
      const double x1 = g.X(std::min(i0 + N, W - 1)) - origin.x(), y1 = g.Y(std::min(j0 + N, H - 1)) - origin.y();
      c.box = Eigen::AlignedBox3d(Eigen::Vector3d(x0, y0, zmin - skirt - origin.z()),
                                  Eigen::Vector3d(x1, y1, zmax - origin.z()));
      if (all_valid && any_full) {
        c.range = shared_range;
        c.block_range = shared.block_range;
      } else {
        for (int l = 0; l < chunk_levels; ++l) c.range[l] = build(src, i0, j0, l, &c);
      }
      for (int l = chunk_levels; l < levels_; ++l) c.range[l] = c.range[0];
      // level-0 block bounds
      for (int bj = 0; bj < blocks; ++bj) {
        for (int bi = 0; bi < blocks; ++bi) {
          double lo = 1e300, hi = -1e300;
          for (int b = bj * kBlockQuads; b <= (bj + 1) * kBlockQuads; ++b) {
            for (int a = bi * kBlockQuads; a <= (bi + 1) * kBlockQuads; ++a) {
              if (!src.Valid(i0 + a, j0 + b)) continue;
              lo = std::min(lo, src.Z(i0 + a, j0 + b));
              hi = std::max(hi, src.Z(i0 + a, j0 + b));
            }
          }
          if (lo > hi) lo = hi = 0;
          const double bx0 = g.X(std::min(i0 + bi * kBlockQuads, W - 1)) - origin.x();
          const double by0 = g.Y(std::min(j0 + bj * kBlockQuads, H - 1)) - origin.y();
          const double bx1 = g.X(std::min(i0 + (bi + 1) * kBlockQuads, W - 1)) - origin.x();
          const double by1 = g.Y(std::min(j0 + (bj + 1) * kBlockQuads, H - 1)) - origin.y();
          c.block_box.emplace_back(Eigen::Vector3d(bx0, by0, lo - origin.z()), Eigen::Vector3d(bx1, by1, hi - origin.z()));
        }
      }
      bounds_.extend(c.box);
      chunks_.push_back(std::move(c));
    }
  }
}

int64_t ChunkedTerrain::full_triangles() const {
  int64_t n = 0;
  for (const Chunk& c : chunks_) n += Triangles(c, 0);
  return n;
}

bool ChunkedTerrain::InFrustum(const Eigen::Matrix4d& m, const Eigen::AlignedBox3d& box) {
  for (int r = 0; r < 3; ++r) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const Eigen::Vector4d p = m.row(3).transpose() + sign * m.row(r).transpose();
      const Eigen::Vector3d v(p.x() >= 0 ? box.max().x() : box.min().x(), p.y() >= 0 ? box.max().y() : box.min().y(),
                              p.z() >= 0 ? box.max().z() : box.min().z());
      if (p.head<3>().dot(v) + p.w() < 0) return false;
    }
  }
  return true;
}

void ChunkedTerrain::Select(const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye, double focal_px,
                            double tolerance_px, int64_t budget, bool cull, Selection* out) const {
  SELENE_THROW_UNLESS(tolerance_px > 0 && budget > 0, "LOD tolerance {} px and budget {} must be > 0", tolerance_px,
                      budget);
  double tol = tolerance_px;
  for (int attempt = 0; attempt < 40; ++attempt) {
    out->picks.clear();
    out->triangles = 0;
    out->culled = 0;
    for (int k = 0; k < static_cast<int>(chunks_.size()); ++k) {
      const Chunk& c = chunks_[k];
      if (c.range[0].count == 0) continue;
      if (cull && !InFrustum(clip, c.box)) {
        ++out->culled;
        continue;
      }
      const double d = std::max(c.box.exteriorDistance(eye), 1e-3);
      int level = 0;
      while (level + 1 < levels_ && c.error[level + 1] * focal_px / d <= tol) ++level;
      out->picks.push_back({k, level, d});
      out->triangles += Triangles(c, level);
    }
    out->tolerance_px = tol;
    if (out->triangles <= budget) break;
    tol *= 1.5;
  }
  std::sort(out->picks.begin(), out->picks.end(), [](const Pick& a, const Pick& b) { return a.distance < b.distance; });
}

}  // namespace selene::render
