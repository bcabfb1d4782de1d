// Simple meshes for the scene's objects (rover parts, rocks, habitat, the
// line-of-sight ornament), triangle lists with per-vertex normals.
#pragma once

#include <cstdint>
#include <vector>

namespace selene::render {

struct Mesh {
  std::vector<float> vertices;  // x y z nx ny nz, interleaved
  std::vector<uint32_t> indices;
};

// Axis-aligned unit box [-0.5, 0.5]^3 (flat normals).
Mesh UnitBox();
// Cylinder of radius 1 along y from -0.5 to 0.5 with caps, `segments` around.
Mesh UnitCylinderY(int segments);
// Cylinder of radius 1 along z from 0 to 1 with a top cap.
Mesh UnitCylinderZ(int segments);
// Upper half of the unit sphere (z >= 0), a dome of radius 1 and height 1.
Mesh UnitDome(int segments, int rings);
// Octahedron of radius 1: the line-of-sight ornament.
Mesh UnitOctahedron();

}  // namespace selene::render
