// GLSL sources of the renderer (OpenGL 4.5 core). The reflectance functions
// follow photometry.cc term by term; keep the two in step.
//
// The scene fragment shader is compiled in variants (the renderer prepends
// #defines: KIND 0/1/2, NORMAL_MAP, SHADOWS, SOFT, ROVER_SHADOW, EARTH,
// LIGHTS): a software rasterizer runs both sides of every branch under a
// mask, so features that are off must not be in the code at all.
#pragma once

namespace selene::render::shaders {

inline constexpr const char* kSceneVertex = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec4 a_inst;    // rocks: x y z (base, relative to the origin), radius
layout(location = 3) in float a_inst_h; // rocks: height
uniform mat4 u_model;
uniform mat3 u_normal;
uniform mat4 u_clip;
uniform int u_instanced;
out vec3 v_pos;
out vec3 v_nrm;
void main() {
  vec3 p;
  vec3 n;
  if (u_instanced == 1) {
    p = vec3(a_inst.xy + a_pos.xy * a_inst.w, a_inst.z + a_pos.z * a_inst_h);
    n = normalize(vec3(a_nrm.xy / a_inst.w, a_nrm.z / a_inst_h));
  } else {
    p = (u_model * vec4(a_pos, 1.0)).xyz;
    n = normalize(u_normal * a_nrm);
  }
  v_pos = p;
  v_nrm = n;
  gl_Position = u_clip * vec4(p, 1.0);
}
)";

inline constexpr const char* kSceneFragment = R"(
in vec3 v_pos;
in vec3 v_nrm;
layout(location = 0) out vec4 o_radiance;  // r: radiance W/m^2/sr, g: Sun visibility
layout(location = 1) out vec4 o_position;  // xyz relative to the origin, w = 1 (0: sky)
layout(location = 2) out vec4 o_rgb;       // 8-bit sRGB after exposure
uniform float u_albedo;
uniform vec4 u_hapke;      // w, b, B0, h
uniform vec3 u_sun_dir;
uniform float u_sun_E;
uniform vec3 u_earth_dir;
uniform float u_earth_E;
uniform vec3 u_eye;
uniform float u_bounce;    // ground albedo x E_sun x max(0, sun z)
uniform float u_ambient;
uniform float u_exposure;  // 1 / white radiance
uniform sampler2DShadow u_static_cmp;
uniform sampler2D u_static_raw;
uniform mat4 u_static_clip;
uniform vec2 u_static_texel;   // world metres a texel, depth range (m)
uniform sampler2DShadow u_rover_cmp;
uniform mat4 u_rover_clip;
uniform vec2 u_rover_texel;
uniform float u_tan_sun;
uniform sampler2D u_normals;      // xy of the unit normal (z >= 0 follows)
uniform vec4 u_normal_xform;      // uv = (xy - zw) * xy scale
uniform sampler2D u_chunk_error;  // per terrain chunk: LOD error (m) of the casters (r) and of this view (g)
uniform vec4 u_chunk_xform;       // uv = (xy - zw) * xy scale
uniform int u_lights;
uniform vec3 u_light_pos[4];
uniform vec3 u_light_dir[4];
uniform float u_light_I[4];
uniform float u_light_cos[4];

const float PI = 3.14159265358979;

float H(float x, float w) { return (1.0 + 2.0 * x) / (1.0 + 2.0 * sqrt(1.0 - w) * x); }

// bidirectional reflectance (1/sr), photometry.cc Reflectance(); the phase
// angle enters through cos g (and tan(g/2) = sqrt((1 - cos g) / (1 + cos g)))
float Reflectance(vec3 n, vec3 l, vec3 v) {
  float ci = dot(n, l), ce = dot(n, v);
  if (ci <= 0.0 || ce <= 0.0) return 0.0;
  float cg = clamp(dot(l, v), -1.0, 1.0);
#if KIND == 0
  return u_albedo * ci / PI;
#elif KIND == 1
  float gd = degrees(acos(cg));
  float L = 1.0 - 0.019 * gd + 2.42e-4 * gd * gd - 1.46e-6 * gd * gd * gd;
  return u_albedo / PI * (2.0 * L * ci / (ci + ce) + (1.0 - L) * ci);
#else
  float w = u_hapke.x, b = u_hapke.y, B0 = u_hapke.z, h = u_hapke.w;
  float q = 1.0 + 2.0 * b * cg + b * b;
  float p = (1.0 - b * b) / (q * sqrt(q));
  float B = B0 / (1.0 + sqrt(max(1.0 - cg, 0.0) / (1.0 + cg + 1e-7)) / h);
  return w / (4.0 * PI) * ci / (ci + ce) * ((1.0 + B) * p + H(ci, w) * H(ce, w) - 1.0);
#endif
}

const vec2 kDisc[16] = vec2[](
  vec2(-0.942, -0.399), vec2(0.946, -0.769), vec2(-0.094, -0.929), vec2(0.345, 0.294),
  vec2(-0.916, 0.458), vec2(-0.815, -0.879), vec2(-0.383, 0.277), vec2(0.975, 0.756),
  vec2(0.443, -0.975), vec2(0.537, -0.474), vec2(-0.265, -0.419), vec2(0.792, 0.191),
  vec2(-0.242, 0.997), vec2(-0.814, 0.914), vec2(0.200, 0.786), vec2(0.144, -0.141));

vec3 ShadowCoord(mat4 clip, vec2 texel, vec3 p, vec3 n) {
  vec4 s = clip * vec4(p + n * (1.5 * texel.x), 1.0);
  return s.xyz / s.w * 0.5 + 0.5;
}

float StaticVisibility(vec3 p, vec3 n) {
  // looked up above the surface by the two meshes' LOD errors, so a coarser
  // caster surface above this one does not shadow it
  vec2 lod = texture(u_chunk_error, (p.xy - u_chunk_xform.zw) * u_chunk_xform.xy).rg;
  vec3 c = ShadowCoord(u_static_clip, u_static_texel, p + n * (lod.r + lod.g), n);
  if (any(lessThan(c.xy, vec2(0.0))) || any(greaterThan(c.xy, vec2(1.0))) || c.z > 1.0) return 1.0;
  float bias = 1.0 * u_static_texel.x / u_static_texel.y;
  vec2 ts = 1.0 / vec2(textureSize(u_static_raw, 0));
#if !SOFT
  return texture(u_static_cmp, vec3(c.xy, c.z - bias));
#else
  // percentage-closer soft shadows: blockers' mean depth, then a filter as
  // wide as the Sun's disc makes the penumbra at that distance
  float search = 8.0, sum = 0.0;
  int n_block = 0;
  for (int k = 0; k < 16; ++k) {
    float d = texture(u_static_raw, c.xy + kDisc[k] * search * ts).r;
    if (d < c.z - bias) { sum += d; ++n_block; }
  }
  if (n_block == 0) return 1.0;
  float blocker_m = (c.z - sum / float(n_block)) * u_static_texel.y;
  float radius = clamp(blocker_m * u_tan_sun / u_static_texel.x, 1.0, 24.0);
  float lit = 0.0;
  for (int k = 0; k < 16; ++k) lit += texture(u_static_cmp, vec3(c.xy + kDisc[k] * radius * ts, c.z - bias));
  return lit / 16.0;
#endif
}

float RoverVisibility(vec3 p, vec3 n) {
#if !ROVER_SHADOW
  return 1.0;
#else
  vec3 c = ShadowCoord(u_rover_clip, u_rover_texel, p, n);
  if (any(lessThan(c.xy, vec2(0.0))) || any(greaterThan(c.xy, vec2(1.0))) || c.z > 1.0) return 1.0;
  return texture(u_rover_cmp, vec3(c.xy, c.z - 1.0 * u_rover_texel.x / u_rover_texel.y));
#endif
}

float Srgb(float x) { return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055; }

void main() {
#if NORMAL_MAP
  vec2 nxy = texture(u_normals, (v_pos.xy - u_normal_xform.zw) * u_normal_xform.xy).xy;
  vec3 n = vec3(nxy, sqrt(max(1.0 - dot(nxy, nxy), 0.0)));
#else
  vec3 n = normalize(v_nrm);
#endif
  vec3 v = normalize(u_eye - v_pos);
#if SHADOWS
  float vis = min(StaticVisibility(v_pos, n), RoverVisibility(v_pos, n));
#else
  float vis = 1.0;
#endif
  float L = Reflectance(n, u_sun_dir, v) * u_sun_E * vis;
#if EARTH
  L += Reflectance(n, u_earth_dir, v) * u_earth_E;
#endif
  L += u_albedo / PI * u_bounce * 0.5 * (1.0 - n.z);
#if LIGHTS
  for (int k = 0; k < u_lights; ++k) {
    vec3 d = u_light_pos[k] - v_pos;
    float r2 = max(dot(d, d), 1e-4);
    vec3 l = d * inversesqrt(r2);
    float c = dot(-l, u_light_dir[k]);
    float cone = smoothstep(u_light_cos[k], mix(u_light_cos[k], 1.0, 0.2), c);
    L += Reflectance(n, l, v) * u_light_I[k] * cone / r2;
  }
#endif
  L += u_ambient;
  o_radiance = vec4(L, vis, 0.0, 1.0);
  o_position = vec4(v_pos, 1.0);
  float s = Srgb(clamp(L * u_exposure, 0.0, 1.0));
  o_rgb = vec4(s, s, s, 1.0);
}
)";

// depth only (shadow maps) and flat colour (line of sight)
inline constexpr const char* kFlatFragment = R"(#version 450 core
in vec3 v_pos;
in vec3 v_nrm;
layout(location = 0) out vec4 o_color;
uniform vec3 u_color;
void main() { o_color = vec4(u_color, 1.0); }
)";

// overlays on the 8-bit image only (output 2), never on the radiance
inline constexpr const char* kOverlayFragment = R"(#version 450 core
in vec3 v_pos;
in vec3 v_nrm;
layout(location = 2) out vec4 o_rgb;
uniform vec3 u_color;
void main() { o_rgb = vec4(u_color, 1.0); }
)";

// The Earth's disc in the sky: a quad about its direction, at the far
// plane (depth 1, drawn where the cleared depth is: behind everything),
// each pixel its ray's hit on a sphere of angular radius u_radius about
// u_dir (distance 1, radius sin u_radius: the tangent cone's half-angle is
// u_radius), shaded as a Lambert sphere lit from u_to_sun, its edge
// antialiased over a pixel (u_pixel_rad). The sky stays sky: position w 0.
inline constexpr const char* kEarthVertex = R"(#version 450 core
layout(location = 0) in vec3 a_dir;  // from the eye, world axes
uniform mat4 u_clip;
uniform vec3 u_eye;
out vec3 v_dir;
void main() {
  v_dir = a_dir;
  gl_Position = u_clip * vec4(u_eye + a_dir, 1.0);
  gl_Position.z = gl_Position.w;  // the far plane
}
)";

inline constexpr const char* kEarthFragment = R"(#version 450 core
in vec3 v_dir;
layout(location = 0) out vec4 o_radiance;
layout(location = 1) out vec4 o_position;
layout(location = 2) out vec4 o_rgb;
uniform vec3 u_dir;
uniform vec3 u_to_sun;
uniform float u_radius;
uniform float u_pixel_rad;
uniform float u_radiance;  // albedo x E_sun / pi: the subsolar point's
uniform float u_exposure;
float Srgb(float x) { return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055; }
void main() {
  vec3 d = normalize(v_dir);
  float c = clamp(dot(d, u_dir), -1.0, 1.0);
  float theta = acos(c);
  float cover = clamp((u_radius - theta) / u_pixel_rad + 0.5, 0.0, 1.0);
  if (cover <= 0.0) discard;
  float R = sin(u_radius);
  float t = c - sqrt(max(c * c - 1.0 + R * R, 0.0));
  vec3 n = normalize(t * d - u_dir);
  float L = u_radiance * max(dot(n, u_to_sun), 0.0) * cover;
  o_radiance = vec4(L, 0.0, 0.0, 1.0);
  o_position = vec4(0.0);
  float s = Srgb(clamp(L * u_exposure, 0.0, 1.0));
  o_rgb = vec4(s, s, s, 1.0);
}
)";

}  // namespace selene::render::shaders
