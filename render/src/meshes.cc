#include "meshes.h"

#include <cmath>
#include <numbers>

namespace selene::render {

namespace {

void Vertex(Mesh* m, float x, float y, float z, float nx, float ny, float nz) {
  m->vertices.insert(m->vertices.end(), {x, y, z, nx, ny, nz});
}
uint32_t Count(const Mesh& m) { return static_cast<uint32_t>(m.vertices.size() / 6); }

}  // namespace

Mesh UnitBox() {
  Mesh m;
  // six faces with their own vertices (flat normals); u x v = n
  const float f[6][3][3] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                            {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},  {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                            {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}};
  for (const auto& face : f) {
    const float* n = face[0];
    const float* u = face[1];
    const float* v = face[2];
    const uint32_t b = Count(m);
    for (int k = 0; k < 4; ++k) {
      const float su = (k == 1 || k == 2) ? 0.5f : -0.5f, sv = (k >= 2) ? 0.5f : -0.5f;
      Vertex(&m, 0.5f * n[0] + su * u[0] + sv * v[0], 0.5f * n[1] + su * u[1] + sv * v[1],
             0.5f * n[2] + su * u[2] + sv * v[2], n[0], n[1], n[2]);
    }
    m.indices.insert(m.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  return m;
}

namespace {

// Cylinder of radius 1 between axis coordinates a0 and a1, axis `axis`
// (1 = y, 2 = z); caps where asked.
Mesh Cylinder(int segments, int axis, float a0, float a1, bool cap0, bool cap1) {
  Mesh m;
  auto put = [&](float c, float s, float a, float nc, float ns, float na) {
    if (axis == 1) {
      Vertex(&m, c, a, s, nc, na, ns);
    } else {
      Vertex(&m, c, s, a, nc, ns, na);
    }
  };
  const uint32_t side = Count(m);
  for (int k = 0; k <= segments; ++k) {
    const float t = 2 * std::numbers::pi_v<float> * k / segments;
    put(std::cos(t), std::sin(t), a0, std::cos(t), std::sin(t), 0);
    put(std::cos(t), std::sin(t), a1, std::cos(t), std::sin(t), 0);
  }
  // winding: outward seen from outside; for axis y the (c, s) plane is x-z,
  // whose orientation flips relative to z's x-y, so swap accordingly
  const bool flip = axis == 1;
  for (int k = 0; k < segments; ++k) {
    const uint32_t a = side + 2 * k, b = a + 1, c = a + 2, d = a + 3;
    if (!flip) {
      m.indices.insert(m.indices.end(), {a, c, d, a, d, b});
    } else {
      m.indices.insert(m.indices.end(), {a, d, c, a, b, d});
    }
  }
  for (int cap = 0; cap < 2; ++cap) {
    if ((cap == 0 && !cap0) || (cap == 1 && !cap1)) continue;
    const float a = cap == 0 ? a0 : a1, na = cap == 0 ? -1.0f : 1.0f;
    const uint32_t centre = Count(m);
    put(0, 0, a, 0, 0, na);
    for (int k = 0; k <= segments; ++k) {
      const float t = 2 * std::numbers::pi_v<float> * k / segments;
      put(std::cos(t), std::sin(t), a, 0, 0, na);
    }
    for (int k = 0; k < segments; ++k) {
      const uint32_t p = centre + 1 + k, q = p + 1;
      const bool ccw = (cap == 1) != flip;
      if (ccw) {
        m.indices.insert(m.indices.end(), {centre, p, q});
      } else {
        m.indices.insert(m.indices.end(), {centre, q, p});
      }
    }
  }
  return m;
}

}  // namespace

Mesh UnitCylinderY(int segments) { return Cylinder(segments, 1, -0.5f, 0.5f, true, true); }
Mesh UnitCylinderZ(int segments) { return Cylinder(segments, 2, 0.0f, 1.0f, false, true); }

Mesh UnitDome(int segments, int rings) {
  Mesh m;
  for (int r = 0; r <= rings; ++r) {
    const float phi = 0.5f * std::numbers::pi_v<float> * r / rings;  // from the equator up
    for (int k = 0; k <= segments; ++k) {
      const float t = 2 * std::numbers::pi_v<float> * k / segments;
      const float x = std::cos(phi) * std::cos(t), y = std::cos(phi) * std::sin(t), z = std::sin(phi);
      Vertex(&m, x, y, z, x, y, z);
    }
  }
  const uint32_t row = static_cast<uint32_t>(segments + 1);
  for (int r = 0; r < rings; ++r) {
    for (int k = 0; k < segments; ++k) {
      const uint32_t a = r * row + k, b = a + 1, c = a + row, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  }
  return m;
}

Mesh UnitOctahedron() {
  Mesh m;
  const float p[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const int faces[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& f : faces) {
    float n[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) n[c] += p[f[k]][c];
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const uint32_t b = Count(m);
    for (int k = 0; k < 3; ++k) Vertex(&m, p[f[k]][0], p[f[k]][1], p[f[k]][2], n[0] / len, n[1] / len, n[2] / len);
    m.indices.insert(m.indices.end(), {b, b + 1, b + 2});
  }
  return m;
}

}  // namespace selene::render
