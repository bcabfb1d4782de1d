// Terrain as chunked level of detail (after Ulrich's "chunked LOD"): the
// height grid is cut into square chunks of chunk_quads x chunk_quads cells;
// each chunk has levels at post strides 1, 2, 4, ... with the geometric
// error of each (the largest height difference between the level's surface
// and the full grid over the chunk). A view takes, per chunk inside its
// frustum, the coarsest level whose error projects to no more than a pixel
// tolerance, and raises the tolerance until the triangle budget holds.
// Skirts (a strip hanging below each chunk edge, as deep as the chunk's
// largest error) hide the cracks where neighbours take different levels.
//
// Level 0 is drawn in blocks of 16 x 16 cells, each with its own bounds,
// so a narrow view (a line-of-sight query) draws only the blocks along it.
//
// Missing posts leave holes: a cell with a missing corner has no triangles.
// Everything here is CPU-side (no GL); the renderer uploads it once.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "selene/terrain/height_grid.h"

namespace selene::render {

struct TerrainMeshOptions {
  int chunk_quads = 64;               // cells a chunk side: 16, 32, 64 or 128
  double vertical_exaggeration = 1.0;  // heights scaled about 0 (the crater test uses 4)
};

class ChunkedTerrain {
 public:
  static constexpr int kBlockQuads = 16;
  static constexpr int kMaxLevels = 8;

  struct Range {
    uint32_t first = 0, count = 0;  // into indices()
  };
  struct Chunk {
    int ci = 0, cj = 0;        // chunk column and row
    int32_t base_vertex = 0;   // its first vertex in vertices()
    Eigen::AlignedBox3d box;   // bounds relative to the origin, skirts included
    std::array<double, kMaxLevels> error{};  // metres, per level
    std::array<Range, kMaxLevels> range{};   // each level's triangles (skirts included)
    std::vector<Eigen::AlignedBox3d> block_box;  // level-0 blocks, row-major
    std::vector<Range> block_range;              // their triangles (no skirts)
  };

  // origin: world point subtracted from every vertex (floats keep mm at km).
  // Throws selene::Error for a grid smaller than 2 x 2 posts or bad options.
  ChunkedTerrain(const terrain::HeightGrid& grid, const TerrainMeshOptions& options, const Eigen::Vector3d& origin);

  const std::vector<float>& vertices() const { return vertices_; }  // x y z nx ny nz, relative to the origin
  const std::vector<uint32_t>& indices() const { return indices_; }
  const std::vector<Chunk>& chunks() const { return chunks_; }
  int levels() const { return levels_; }
  const Eigen::Vector3d& origin() const { return origin_; }
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }  // relative to the origin
  int64_t full_triangles() const;  // every chunk at level 0
  // The unit normal's x and y at every post of the grid (row-major, x
  // fastest; z = sqrt(1 - x^2 - y^2)), for shading detail beyond the level
  // drawn; 0, 0 at missing posts.
  const std::vector<float>& post_normals() const { return post_normals_; }
  int grid_width() const { return grid_w_; }
  int grid_height() const { return grid_h_; }
  const terrain::GridGeometry& grid_geometry() const { return geometry_; }

  struct Pick {
    int chunk = 0, level = 0;
    double distance = 0;  // eye to the chunk's box
  };
  struct Selection {
    std::vector<Pick> picks;
    int64_t triangles = 0;
    double tolerance_px = 0;  // the tolerance that met the budget
    int culled = 0;           // chunks outside the frustum
  };
  // clip: projection x view (relative to the origin); eye relative to the
  // origin; focal_px the projection's focal length in pixels. cull = false
  // keeps every chunk (a shadow pass). Fills out (reusing its storage).
  void Select(const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye, double focal_px, double tolerance_px,
              int64_t triangle_budget, bool cull, Selection* out) const;

  // Whether a box (relative to the origin) is at least partly inside the
  // frustum of a clip matrix.
  static bool InFrustum(const Eigen::Matrix4d& clip, const Eigen::AlignedBox3d& box);

 private:
  uint32_t Triangles(const Chunk& c, int level) const { return c.range[level].count / 3; }
  std::vector<float> vertices_;
  std::vector<uint32_t> indices_;
  std::vector<Chunk> chunks_;
  std::vector<float> post_normals_;
  int grid_w_ = 0, grid_h_ = 0;
  terrain::GridGeometry geometry_;
  int levels_ = 1;
  Eigen::Vector3d origin_;
  Eigen::AlignedBox3d bounds_;
};

}  // namespace selene::render
