#include "renderer_impl.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "selene/render/camera.h"

namespace selene::render {

void BindProgram(DrawContext* dc, const GlProgram* p) {
  if (p == dc->program) return;
  dc->program = p;
  glUseProgram(p->id());
  const Eigen::Matrix4f clip = dc->clip.cast<float>();
  glUniformMatrix4fv(p->Uniform("u_clip"), 1, GL_FALSE, clip.data());
  glUniform1i(p->Uniform("u_instanced"), 0);
}

void SetModel(const DrawContext& dc, const Eigen::Matrix4d& model) {
  const Eigen::Matrix4f mf = F(model);
  glUniformMatrix4fv(dc.program->Uniform("u_model"), 1, GL_FALSE, mf.data());
  const Eigen::Matrix3f nm = model.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
  glUniformMatrix3fv(dc.program->Uniform("u_normal"), 1, GL_FALSE, nm.data());
}

void SetMaterial(DrawContext* dc, int kind, double albedo, bool normal_map) {
  if (dc->pass != Pass::kColor) return;
  BindProgram(dc, dc->variant(kind, normal_map));
  glUniform1f(dc->program->Uniform("u_albedo"), static_cast<float>(albedo));
}

void SetColor(const DrawContext& dc, float r, float g, float b) {
  if (dc.pass == Pass::kFlat) glUniform3f(dc.program->Uniform("u_color"), r, g, b);
}

void DrawMesh(const GpuMesh& g) {
  glBindVertexArray(g.vao);
  glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
}

Eigen::Matrix4d Scaled(const Eigen::Isometry3d& pose, const Eigen::Vector3d& scale, const Eigen::Vector3d& origin) {
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.translation() = pose.translation() - origin;
  a.linear() = pose.linear() * scale.asDiagonal();
  return a.matrix();
}

// Draws the scene's parts for one pass. terrain: the chunks to draw;
// blocks: draw level 0 by blocks inside the frustum (line of sight).
void DrawAll(Renderer::Impl& m, const RendererOptions& o, DrawContext dc, const ChunkedTerrain::Selection& sel,
             bool blocks, bool statics, bool rover, const Eigen::Vector3d& eye_world, double focal_px, FrameStats* stats) {
  {
    const GlProgram* first = dc.program;
    dc.program = nullptr;
    BindProgram(&dc, first);
  }
  const int regolith = static_cast<int>(o.photometry.model);
  const double regolith_albedo = o.photometry.albedo;
  if (statics && m.terrain) {
    SetMaterial(&dc, regolith, regolith_albedo, true);
    SetModel(dc, Eigen::Matrix4d::Identity());
    SetColor(dc, 0, 0, 0);
    glBindVertexArray(m.terrain_vao);
    for (const auto& p : sel.picks) {
      const ChunkedTerrain::Chunk& c = m.terrain->chunks()[p.chunk];
      if (blocks) {
        for (size_t b = 0; b < c.block_range.size(); ++b) {
          const auto& r = c.block_range[b];
          if (r.count == 0 || !ChunkedTerrain::InFrustum(dc.clip, c.block_box[b])) continue;
          glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                                   reinterpret_cast<const void*>(static_cast<uintptr_t>(r.first) * 4), c.base_vertex);
        }
      } else {
        const auto& r = c.range[p.level];
        glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                                 reinterpret_cast<const void*>(static_cast<uintptr_t>(r.first) * 4), c.base_vertex);
      }
    }
    SetMaterial(&dc, regolith, regolith_albedo);
    SetModel(dc, Eigen::Matrix4d::Identity());
    // small rocks near the eye, instanced domes
    if (!m.rock_buckets.empty() && o.rock_range_m > 0) {
      m.rock_scratch.clear();
      const double rr = o.rock_range_m;
      const int64_t b0x = static_cast<int64_t>(std::floor((eye_world.x() - rr) / Renderer::Impl::kBucket));
      const int64_t b1x = static_cast<int64_t>(std::floor((eye_world.x() + rr) / Renderer::Impl::kBucket));
      const int64_t b0y = static_cast<int64_t>(std::floor((eye_world.y() - rr) / Renderer::Impl::kBucket));
      const int64_t b1y = static_cast<int64_t>(std::floor((eye_world.y() + rr) / Renderer::Impl::kBucket));
      for (int64_t bx = b0x; bx <= b1x; ++bx) {
        for (int64_t by = b0y; by <= b1y; ++by) {
          auto it = m.rock_buckets.find((bx << 32) ^ static_cast<int64_t>(static_cast<uint32_t>(by)));
          if (it == m.rock_buckets.end()) continue;
          for (const terrain::Rock& r : it->second) {
            const double dx = r.x - eye_world.x(), dy = r.y - eye_world.y();
            const double d2 = dx * dx + dy * dy;
            if (d2 > rr * rr || r.diameter * r.diameter * focal_px * focal_px < 9 * d2) continue;  // under 3 px
            const auto z = m.grid.Sample(r.x, r.y);
            if (!z) continue;
            const double zr = *z * o.terrain.vertical_exaggeration;
            const Eigen::AlignedBox3d box(Eigen::Vector3d(r.x - r.diameter, r.y - r.diameter, zr) - m.origin,
                                          Eigen::Vector3d(r.x + r.diameter, r.y + r.diameter, zr + r.height) - m.origin);
            if (!ChunkedTerrain::InFrustum(dc.clip, box)) continue;
            // sunk by a tenth of its height so its foot meets the ground
            m.rock_scratch.insert(m.rock_scratch.end(),
                                  {static_cast<float>(r.x - m.origin.x()), static_cast<float>(r.y - m.origin.y()),
                                   static_cast<float>(zr - 0.1 * r.height - m.origin.z()),
                                   static_cast<float>(0.5 * r.diameter), static_cast<float>(1.1 * r.height)});
          }
        }
      }
      const size_t n = m.rock_scratch.size() / 5;
      if (n > 0) {
        if (n > m.rock_capacity) {
          m.rock_capacity = 2 * n;
          glNamedBufferData(m.rock_instances, static_cast<GLsizeiptr>(m.rock_capacity * 5 * sizeof(float)), nullptr,
                            GL_STREAM_DRAW);
        }
        glNamedBufferSubData(m.rock_instances, 0, static_cast<GLsizeiptr>(m.rock_scratch.size() * sizeof(float)),
                             m.rock_scratch.data());
        glUniform1i(dc.program->Uniform("u_instanced"), 1);
        glBindVertexArray(m.dome.vao);
        glDrawElementsInstanced(GL_TRIANGLES, m.dome.count, GL_UNSIGNED_INT, nullptr, static_cast<GLsizei>(n));
        glUniform1i(dc.program->Uniform("u_instanced"), 0);
      }
      if (stats) stats->rocks_drawn = static_cast<int>(n);
    }
    SetMaterial(&dc, regolith, regolith_albedo);
    for (const SceneBox& b : m.boxes) {
      SetModel(dc, Scaled(b.pose, b.size, m.origin));
      DrawMesh(m.box);
    }
    if (m.habitat) {
      SetMaterial(&dc, 0, 0.7);
      Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
      base.translation() = *m.habitat;
      SetModel(dc, Scaled(base, Eigen::Vector3d(m.habitat_r, m.habitat_r, m.habitat_h), m.origin));
      DrawMesh(m.cyl_z);
      base.translation().z() += m.habitat_h;
      SetModel(dc, Scaled(base, Eigen::Vector3d(m.habitat_r, m.habitat_r, 0.5 * m.habitat_r), m.origin));
      DrawMesh(m.dome);
    }
  }
  if (rover && m.vehicle && m.rover_state) {
    const vehicle::VehicleDescription& v = *m.vehicle;
    const vehicle::RoverState& s = *m.rover_state;
    const Eigen::Isometry3d body = BodyToWorld(s);
    auto part = [&](const GpuMesh& mesh, const Eigen::Isometry3d& local, const Eigen::Vector3d& size, double albedo) {
      SetMaterial(&dc, 0, albedo);
      SetModel(dc, Scaled(body * local, size, m.origin));
      DrawMesh(mesh);
    };
    auto at = [](double x, double y, double z) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() = Eigen::Vector3d(x, y, z);
      return t;
    };
    // the body box holds chassis and cabin: the chassis its lower 40 %, the
    // cabin the upper 60 %, shorter and set forward
    const double h = v.cg_height_m, bottom = v.belly_clearance_m - h;
    const double top = bottom + v.body_height_m, split = bottom + 0.4 * v.body_height_m;
    part(m.box, at(0, 0, 0.5 * (bottom + split)), {v.body_length_m, v.body_width_m, split - bottom}, 0.6);
    part(m.box, at(0.15 * v.body_length_m, 0, 0.5 * (split + top)),
         {0.6 * v.body_length_m, 0.9 * v.body_width_m, top - split}, 0.75);
    // mast and pan/tilt head
    const Eigen::Vector3d head = m.mast.head_body;
    part(m.cyl_z, at(head.x(), head.y(), top), {0.04, 0.04, std::max(head.z() - top, 0.01)}, 0.5);
    Eigen::Isometry3d head_pose = at(head.x(), head.y(), head.z());
    head_pose.linear() = (Eigen::AngleAxisd(m.mast.pan_rad, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(-m.mast.tilt_rad, Eigen::Vector3d::UnitY()))
                             .toRotationMatrix();
    head_pose.translation() -= head_pose.linear().col(0) * 0.08;  // behind the lenses
    part(m.box, head_pose, {0.12, m.mast.baseline_m + 0.1, 0.1}, 0.3);
    const double r = v.wheel_radius_m;
    for (int k = 0; k < v.wheel_count(); ++k) {
      const double wx = v.wheels[k].x_m, side = v.wheels[k].left ? 1.0 : -1.0, wy = v.wheels[k].y_m;
      const double wz = r - h + s.suspension[k];
      Eigen::Isometry3d wheel = at(wx, wy, wz);
      wheel.linear() = (Eigen::AngleAxisd(s.steer[k], Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(s.wheel_angle[k], Eigen::Vector3d::UnitY()))
                           .toRotationMatrix();
      part(m.cyl_y, wheel, {r, v.wheel_width_m, r}, 0.35);
      // the suspension upright: from the chassis side down to the hub, inboard of the wheel
      const double strut_y = wy - side * (0.5 * v.wheel_width_m + 0.06);
      const double z1 = 0.5 * (bottom + split), z0 = std::min(wz, z1);
      part(m.box, at(wx, strut_y, 0.5 * (z0 + z1)), {0.08, 0.08, std::max(z1 - z0, 0.05)}, 0.5);
      part(m.box, at(wx, 0.5 * (strut_y + side * 0.5 * v.body_width_m), z1),
           {0.08, std::max(std::abs(strut_y - side * 0.5 * v.body_width_m), 0.05), 0.06}, 0.5);
    }
  }
}

double FixedWhite(const RendererOptions& o, const Illumination& sun) {
  return o.white_radiance > 0 ? o.white_radiance
                              : 2 * o.photometry.albedo / std::numbers::pi *
                                    std::max({sun.sun_irradiance, 50 * sun.earth_irradiance, 1e-3});
}

// The uniforms every scene shader variant of a frame shares: photometry,
// the Sun and the Earth, exposure, the shadow maps, the headlights (nl of
// them) and the terrain's normal texture.
void SetFrameUniforms(const Renderer::Impl& m, const RendererOptions& o, const GlProgram& p, int nl,
                      const Eigen::Vector3d& eye) {
  glUniform4f(p.Uniform("u_hapke"), static_cast<float>(o.photometry.hapke.w), static_cast<float>(o.photometry.hapke.b),
              static_cast<float>(o.photometry.hapke.B0), static_cast<float>(o.photometry.hapke.h));
  const Illumination& sun = m.sun;
  auto vec3 = [&](const char* name, const Eigen::Vector3d& v) {
    glUniform3f(p.Uniform(name), static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
  };
  vec3("u_sun_dir", sun.sun_dir);
  glUniform1f(p.Uniform("u_sun_E"), static_cast<float>(sun.sun_irradiance));
  vec3("u_earth_dir", sun.earth_dir);
  glUniform1f(p.Uniform("u_earth_E"), static_cast<float>(sun.earth_irradiance));
  vec3("u_eye", eye - m.origin);
  glUniform1f(p.Uniform("u_bounce"), o.terrain_bounce ? static_cast<float>(o.photometry.albedo * sun.sun_irradiance *
                                                                           std::max(0.0, sun.sun_dir.z()))
                                                       : 0.0f);
  glUniform1f(p.Uniform("u_ambient"), static_cast<float>(o.ambient_radiance));
  glUniform1f(p.Uniform("u_exposure"), static_cast<float>(m.exposure_gain / FixedWhite(o, sun)));
  glUniform1f(p.Uniform("u_tan_sun"), static_cast<float>(std::tan(sun.sun_angular_radius_rad)));
  glBindTextureUnit(1, m.static_map.depth);
  glBindSampler(1, m.cmp_sampler);
  glBindTextureUnit(2, m.static_map.depth);
  glBindSampler(2, m.raw_sampler);
  glBindTextureUnit(3, m.rover_map.depth);
  glBindSampler(3, m.cmp_sampler);
  glUniform1i(p.Uniform("u_static_cmp"), 1);
  glUniform1i(p.Uniform("u_static_raw"), 2);
  glUniform1i(p.Uniform("u_rover_cmp"), 3);
  const Eigen::Matrix4f sc = F(m.static_map.clip), rc = F(m.rover_map.clip);
  glUniformMatrix4fv(p.Uniform("u_static_clip"), 1, GL_FALSE, sc.data());
  glUniformMatrix4fv(p.Uniform("u_rover_clip"), 1, GL_FALSE, rc.data());
  glUniform2f(p.Uniform("u_static_texel"), static_cast<float>(m.static_map.texel_m),
              static_cast<float>(m.static_map.depth_range_m));
  glUniform2f(p.Uniform("u_rover_texel"), static_cast<float>(m.rover_map.texel_m),
              static_cast<float>(m.rover_map.depth_range_m));
  glUniform1i(p.Uniform("u_lights"), nl);
  if (nl > 0) {
    const Eigen::Isometry3d body = BodyToWorld(*m.rover_state);
    for (int i = 0; i < nl; ++i) {
      const Headlight& h = m.lights[i];
      const Eigen::Vector3d pos = body * h.position_body - m.origin, dir = (body.linear() * h.direction_body).normalized();
      vec3(fmt::format("u_light_pos[{}]", i).c_str(), pos);
      vec3(fmt::format("u_light_dir[{}]", i).c_str(), dir);
      glUniform1f(p.Uniform(fmt::format("u_light_I[{}]", i).c_str()), static_cast<float>(h.intensity_W_sr));
      glUniform1f(p.Uniform(fmt::format("u_light_cos[{}]", i).c_str()), static_cast<float>(std::cos(h.half_angle_rad)));
    }
  }
  glUniform1i(p.Uniform("u_normals"), 4);
  glUniform4fv(p.Uniform("u_normal_xform"), 1, m.normal_xform.data());
  glUniform1i(p.Uniform("u_chunk_error"), 5);
  glUniform4fv(p.Uniform("u_chunk_xform"), 1, m.chunk_xform.data());
}

// The colour pass: the scene through its shader variants (each given the
// frame's uniforms on first use), after a depth prepass when asked for.
void DrawColorPass(Renderer::Impl& m, const RendererOptions& o, const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye,
                   double focal, bool shadows, FrameStats* stats) {
  glBindTextureUnit(4, m.terrain_normals);
  glBindSampler(4, 0);
  glBindTextureUnit(5, m.chunk_error);
  glBindSampler(5, 0);
  const Illumination& sun = m.sun;
  const bool rover_shadow = shadows && m.vehicle && m.rover_state;
  const bool earth = sun.earth_irradiance > 0;
  const int nl = m.rover_state ? static_cast<int>(m.lights.size()) : 0;
  std::vector<const GlProgram*> ready;  // frame uniforms set
  auto variant = [&](int kind, bool normal_map) {
    const GlProgram* v = &Variant(m, kind, normal_map, shadows, shadows && o.soft_shadows, rover_shadow, earth, nl > 0);
    if (std::find(ready.begin(), ready.end(), v) == ready.end()) {
      glUseProgram(v->id());
      SetFrameUniforms(m, o, *v, nl, eye);
      ready.push_back(v);
    }
    return v;
  };
  // depth first with the flat shader and no colour writes, then shade only
  // the visible surface (depth equal): every pixel runs the scene shader once
  const bool prepass = o.depth_prepass;
  if (prepass) {
    glColorMaski(2, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    DrawAll(m, o, DrawContext{&m.flat, Pass::kDepth, clip, {}}, m.selection, false, true, true, eye, focal, nullptr);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthFunc(GL_EQUAL);
    glDepthMask(GL_FALSE);
  }
  DrawContext dc{nullptr, Pass::kColor, clip, variant};
  dc.program = variant(static_cast<int>(o.photometry.model), true);
  DrawAll(m, o, dc, m.selection, false, true, true, eye, focal, stats);
}

void DrawEarth(Renderer::Impl& m, const RendererOptions& o, const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye,
               double focal) {
  const Illumination& sky = m.sun;
  const double r = sky.earth_angular_radius_rad;
  if (r <= 0 || focal <= 0) return;
  const Eigen::Vector3d e = sky.earth_dir.normalized();
  if (e.z() < -std::sin(r)) return;
  // a square about e a pixel or two wider than the disc, on the plane at distance 1
  const Eigen::Vector3d t1 = e.unitOrthogonal(), t2 = e.cross(t1);
  const double k = std::tan(r) + 3 / focal;
  float quad[12];
  const double corner[4][2] = {{-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3f q = (e + k * (corner[i][0] * t1 + corner[i][1] * t2)).cast<float>();
    quad[3 * i] = q.x();
    quad[3 * i + 1] = q.y();
    quad[3 * i + 2] = q.z();
  }
  if (!m.earth_vao) {
    glCreateVertexArrays(1, &m.earth_vao);
    glCreateBuffers(1, &m.earth_vbo);
    glNamedBufferData(m.earth_vbo, sizeof(quad), nullptr, GL_STREAM_DRAW);
    glVertexArrayVertexBuffer(m.earth_vao, 0, m.earth_vbo, 0, 3 * sizeof(float));
    glEnableVertexArrayAttrib(m.earth_vao, 0);
    glVertexArrayAttribFormat(m.earth_vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(m.earth_vao, 0, 0);
  }
  glNamedBufferSubData(m.earth_vbo, 0, sizeof(quad), quad);
  const Eigen::Vector3d to_sun =
      sky.earth_sun_dir.squaredNorm() > 0 ? sky.earth_sun_dir.normalized() : sky.sun_dir.normalized();
  const GlProgram& p = m.earth;
  glUseProgram(p.id());
  const Eigen::Matrix4f cf = F(clip);
  glUniformMatrix4fv(p.Uniform("u_clip"), 1, GL_FALSE, cf.data());
  const Eigen::Vector3f eye_rel = (eye - m.origin).cast<float>(), ef = e.cast<float>(), sf = to_sun.cast<float>();
  glUniform3f(p.Uniform("u_eye"), eye_rel.x(), eye_rel.y(), eye_rel.z());
  glUniform3f(p.Uniform("u_dir"), ef.x(), ef.y(), ef.z());
  glUniform3f(p.Uniform("u_to_sun"), sf.x(), sf.y(), sf.z());
  glUniform1f(p.Uniform("u_radius"), static_cast<float>(r));
  glUniform1f(p.Uniform("u_pixel_rad"), static_cast<float>(1 / focal));
  glUniform1f(p.Uniform("u_radiance"), static_cast<float>(kEarthAlbedo * sky.sun_irradiance / std::numbers::pi));
  glUniform1f(p.Uniform("u_exposure"), static_cast<float>(m.exposure_gain / FixedWhite(o, sky)));
  glDepthFunc(GL_LEQUAL);  // the cleared depth (1) only: the sky
  glDepthMask(GL_FALSE);
  glBindVertexArray(m.earth_vao);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
}

// The overlay lines and the LSOS debug line on the 8-bit image of fbo (full:
// its other outputs are restored after).
void DrawOverlayLines(Renderer::Impl& m, const Eigen::Matrix4d& clip, GLuint fbo, bool full) {
  std::vector<Renderer::OverlayLine> lines = m.overlay_lines;
  if (m.sight_overlay)
    lines.push_back({{m.sight_overlay->a, m.sight_overlay->b},
                     m.sight_overlay->visible ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0, 0)});
  // a ribbon has two vertices a point: either side, level across the
  // direction of travel there (the mean of the segments' directions)
  size_t n = 0;
  for (const auto& l : lines) n += (l.width_m > 0 ? 2 : 1) * l.points.size();
  if (n > m.line_capacity) {
    m.line_capacity = 2 * n;
    glNamedBufferData(m.line_vbo, static_cast<GLsizeiptr>(m.line_capacity * 3 * sizeof(float)), nullptr, GL_STREAM_DRAW);
  }
  std::vector<float> pts;
  pts.reserve(3 * n);
  const auto put = [&](const Eigen::Vector3d& q) {
    const Eigen::Vector3f r = (q - m.origin).cast<float>();
    pts.insert(pts.end(), {r.x(), r.y(), r.z()});
  };
  for (const auto& l : lines) {
    const size_t np = l.points.size();
    for (size_t i = 0; i < np; ++i) {
      if (l.width_m <= 0) {
        put(l.points[i]);
        continue;
      }
      const Eigen::Vector3d& a = l.points[i > 0 ? i - 1 : i];
      const Eigen::Vector3d& b = l.points[i + 1 < np ? i + 1 : i];
      Eigen::Vector2d d = (b - a).head<2>();
      if (d.norm() < 1e-9) d = Eigen::Vector2d(1, 0);
      d.normalize();
      const Eigen::Vector3d side = 0.5 * l.width_m * Eigen::Vector3d(-d.y(), d.x(), 0);
      put(l.points[i] + side);
      put(l.points[i] - side);
    }
  }
  glNamedBufferSubData(m.line_vbo, 0, static_cast<GLsizeiptr>(pts.size() * sizeof(float)), pts.data());
  glUseProgram(m.overlay.id());
  const Eigen::Matrix4f cf = F(clip);
  glUniformMatrix4fv(m.overlay.Uniform("u_clip"), 1, GL_FALSE, cf.data());
  const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
  glUniformMatrix4fv(m.overlay.Uniform("u_model"), 1, GL_FALSE, id.data());
  glUniform1i(m.overlay.Uniform("u_instanced"), 0);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_FALSE);
  const GLenum rgb_only[3] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};  // unwritten outputs are undefined
  glNamedFramebufferDrawBuffers(fbo, 3, rgb_only);
  glBindVertexArray(m.line_vao);
  GLint first = 0;
  // ribbons first through everything at 40 % (where terrain hides a
  // stretch of the path the operator still sees it, dimmed), then all
  // with the depth test at full colour
  GLint at = 0;
  glDisable(GL_DEPTH_TEST);
  for (const auto& l : lines) {
    const auto count = static_cast<GLsizei>((l.width_m > 0 ? 2 : 1) * l.points.size());
    if (l.width_m > 0) {
      const Eigen::Vector3f dim = 0.4f * l.rgb;
      glUniform3f(m.overlay.Uniform("u_color"), dim.x(), dim.y(), dim.z());
      glDrawArrays(GL_TRIANGLE_STRIP, at, count);
    }
    at += count;
  }
  glEnable(GL_DEPTH_TEST);
  for (const auto& l : lines) {
    glUniform3f(m.overlay.Uniform("u_color"), l.rgb.x(), l.rgb.y(), l.rgb.z());
    const auto count = static_cast<GLsizei>((l.width_m > 0 ? 2 : 1) * l.points.size());
    glDrawArrays(l.width_m > 0 ? GL_TRIANGLE_STRIP : GL_LINE_STRIP, first, count);
    first += count;
  }
  if (full) {
    const GLenum all[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glNamedFramebufferDrawBuffers(fbo, 3, all);
  }
}

}  // namespace selene::render
