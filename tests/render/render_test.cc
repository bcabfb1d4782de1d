// Golden-scene and behaviour tests of the renderer on Mesa's llvmpipe (or a
// GPU's EGL where one exists). Tolerances are stated per test.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/gl_program.h"
#include "selene/render/photometry.h"
#include "selene/render/render_thread.h"
#include "selene/render/renderer.h"
#include "selene/render/terrain_mesh.h"
#include "selene/vehicle/vehicle_description.h"

#include <atomic>
#include <chrono>
#include <thread>
#include "selene/runtime/check.h"
#include "selene/runtime/random.h"
#include "selene/terrain/synthetic.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"

#include <filesystem>
#include <unistd.h>
#include "support.h"

namespace selene::render {
namespace {

constexpr double kPi = std::numbers::pi;

GlContext& Context() {
  static GlContext ctx;
  ctx.MakeCurrent();
  return ctx;
}

terrain::HeightGrid FlatGrid(int n, double spacing, double z = 0) {
  terrain::HeightGrid g(terrain::GridGeometry{n, n, spacing, spacing, -0.5 * (n - 1) * spacing, -0.5 * (n - 1) * spacing});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) g.Set(i, j, static_cast<float>(z));
  return g;
}

// ---- photometric references, written from the publications ---------------
// (never photometry.cc's Reflectance(), which the shader follows term by
// term: comparing the two would only show that they agree with each other).
// Both as the bidirectional reflectance r (1/sr): radiance = r x E for a
// collimated beam of irradiance E; mu0 = cos i, mu = cos e, g the phase angle.

// Hapke's bidirectional reflectance with isotropic multiple scattering
// (Hapke 1981, JGR 86, 3039; his approximation to Chandrasekhar's H
// function), the shadow-hiding opposition surge of Hapke 1986 (Icarus 67,
// 264) with amplitude B0 and width h, and a one-term Henyey-Greenstein
// single-particle phase function of asymmetry xi (< 0: back-scattering),
// written in the scattering angle theta = pi - g; no macroscopic roughness:
//   r = w / (4 pi) mu0 / (mu0 + mu) {[1 + B(g)] P(g) + H(mu0) H(mu) - 1}
//   B(g) = B0 / (1 + tan(g / 2) / h)
//   P(theta) = (1 - xi^2) / (1 - 2 xi cos theta + xi^2)^(3/2)
//   H(x) = (1 + 2 x) / (1 + 2 gamma x),  gamma = sqrt(1 - w)
double HapkeReference(double w, double xi, double B0, double h, double mu0, double mu, double g) {
  const double gamma = std::sqrt(1 - w);
  const auto H = [gamma](double x) { return (1 + 2 * x) / (1 + 2 * gamma * x); };
  const double theta = kPi - g;
  const double P = (1 - xi * xi) / std::pow(1 - 2 * xi * std::cos(theta) + xi * xi, 1.5);
  const double B = B0 / (1 + std::tan(g / 2) / h);
  return w / (4 * kPi) * mu0 / (mu0 + mu) * ((1 + B) * P + H(mu0) * H(mu) - 1);
}

// McEwen's Lunar-Lambert function (McEwen 1991, Icarus 92, 298) as the
// radiance factor I/F = A [2 L mu0 / (mu0 + mu) + (1 - L) mu0], with his
// cubic for the Moon's limb-darkening weight, g in degrees (McEwen 1996,
// LPSC 27, 841; the ISIS "LunarLambertMcEwen" model):
//   L(g) = 1 - 0.019 g + 0.000242 g^2 - 0.00000146 g^3.
// I/F is pi times the bidirectional reflectance.
double LunarLambertReference(double A, double mu0, double mu, double g_rad) {
  const double g = g_rad * 180 / kPi;
  const double L = 1 + (-0.019) * g + 0.000242 * g * g + (-0.00000146) * g * g * g;
  const double i_over_f = A * (2 * L * mu0 / (mu0 + mu) + (1 - L) * mu0);
  return i_over_f / kPi;
}

// The values render/data/photometry.json holds, from its cited sources:
// Helfenstein & Veverka (1987, Icarus 72, 342) average lunar nearside Hapke
// solution, and a typical lunar normal albedo (Lucey et al. 2006). The
// renderer is given them through LoadPhotometry; that they arrive intact
// is checked where they are used.
struct PhotometryValues {
  double albedo = 0.12, w = 0.21, b = -0.29, B0 = 2.01, h = 0.07;
};

void ExpectLoaded(const Photometry& p, const PhotometryValues& v) {
  EXPECT_DOUBLE_EQ(p.albedo, v.albedo);
  EXPECT_DOUBLE_EQ(p.hapke.w, v.w);
  EXPECT_DOUBLE_EQ(p.hapke.b, v.b);
  EXPECT_DOUBLE_EQ(p.hapke.B0, v.B0);
  EXPECT_DOUBLE_EQ(p.hapke.h, v.h);
}

TEST(GlContext, OpensHeadlessGl45) {
  GlContext& ctx = Context();
  EXPECT_FALSE(ctx.renderer().empty());
  EXPECT_NE(ctx.version().find("4.5"), std::string::npos) << ctx.version();
  std::printf("EGL platform %s, GL_RENDERER %s, GL_VERSION %s\n", ctx.platform().c_str(), ctx.renderer().c_str(),
              ctx.version().c_str());
}

// No usable EGL display: one error naming every platform tried and why.
TEST(GlContext, NoDisplayIsOneClearError) {
  GlContextOptions o;
  o.platform = GlPlatform::kDevice;
  o.device_index = 99;  // no machine has this one
  try {
    GlContext ctx(o);
    FAIL() << "a context on EGL device 99";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no EGL display"), std::string::npos) << msg;
    EXPECT_NE(msg.find("device"), std::string::npos) << msg;
  }
  Context();  // the shared context for the other tests stays current on this thread
}

TEST(GlProgram, CompileErrorNamesTheShaderAndCarriesTheLog) {
  Context();
  try {
    GlProgram p("broken", "#version 450 core\nvoid main() { gl_Position = vec4(0); }\n",
                "#version 450 core\nout vec4 c;\nvoid main() { c = vec4(undeclared_thing); }\n");
    FAIL() << "a broken shader compiled";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("shader 'broken' (fragment) failed to compile"), std::string::npos) << msg;
    EXPECT_NE(msg.find("undeclared_thing"), std::string::npos) << msg;
  }
}

TEST(Renderer, NeedsTerrain) {
  Renderer r(&Context(), RendererOptions{});
  Camera cam;
  try {
    r.Render(cam);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no terrain"), std::string::npos) << e.what();
  }
}

// Auto-exposure's metering: the median of the pixels that receive light
// (the black sky left out) brought to 18 % of white, only ever brighter,
// by at most max_stops; nothing to meter under 1 % lit. And its steps in
// video: none inside a sixth of a stop, at most half a stop a frame, so a
// steady scene settles and then holds.
TEST(AutoExposure, MetersTheLitPixelsMedianAndStepsWithoutFlicker) {
  const double white = 100;
  std::vector<float> dim(1000, 0.5f);
  EXPECT_DOUBLE_EQ(*MeteredExposureGain(dim, white, 10), 0.18 * 100 / 0.5);  // 36x
  std::vector<float> half_sky(1000, 0.0f);
  for (size_t k = 0; k < 500; ++k) half_sky[k] = k < 250 ? 0.4f : 0.6f;
  EXPECT_NEAR(*MeteredExposureGain(half_sky, white, 10), 0.18 * 100 / 0.6, 1e-5);  // the lit half's median
  EXPECT_DOUBLE_EQ(*MeteredExposureGain(std::vector<float>(1000, 80.0f), white, 10), 1.0) << "never darker";
  EXPECT_DOUBLE_EQ(*MeteredExposureGain(std::vector<float>(1000, 1e-6f), white, 10), 1024.0) << "10 stops at most";
  std::vector<float> dark(1000, 0.0f);
  dark[3] = 1.0f;
  EXPECT_FALSE(MeteredExposureGain(dark, white, 10).has_value());
  EXPECT_DOUBLE_EQ(StepExposureGain(4.0, 4.0 * std::exp2(0.1)), 4.0) << "inside the deadband";
  double g = 1;
  int frames = 0;
  for (; frames < 100 && std::abs(std::log2(36.0 / g)) >= 1.0 / 6; ++frames) {
    const double next = StepExposureGain(g, 36.0);
    EXPECT_LE(std::log2(next / g), 0.5 + 1e-12);
    g = next;
  }
  EXPECT_EQ(frames, 11);  // log2(36) = 5.17 stops at half a stop a frame
  EXPECT_DOUBLE_EQ(StepExposureGain(g, 36.0), g) << "settled: it holds";
}

// A scene lit by earthshine alone (the Sun below the horizon) is dim at the
// fixed exposure (white there is 50 times earthshine's Lambert radiance);
// with auto-exposure a still settles with its ground at
// mid grey, and in video it gets there half a stop a frame. A sunlit scene
// keeps the fixed exposure, to the byte.
TEST(Renderer, AutoExposureMakesAnEarthshineLitSceneLegible) {
  RendererOptions fixed;
  fixed.photometry.model = ReflectanceModel::kLambert;
  fixed.terrain_bounce = false;
  fixed.shadows = false;
  RendererOptions ae = fixed;
  ae.auto_exposure = true;
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(64, 64, 40);
  cam.camera_to_world = LookAt({0, 0, 30}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  Illumination earthshine;
  earthshine.sun_dir = Eigen::Vector3d(1, 0, -0.2).normalized();
  earthshine.sun_irradiance = 0;
  earthshine.earth_dir = Eigen::Vector3d(0, 0.5, 1).normalized();
  earthshine.earth_irradiance = 0.05;
  const auto centre = [](const Frame& f) { return static_cast<int>(f.rgb[3 * (32 * 64 + 32)]); };
  Renderer a(&Context(), fixed), b(&Context(), ae);
  for (Renderer* r : {&a, &b}) {
    r->SetTerrain(FlatGrid(65, 1.0));
    r->SetIllumination(earthshine);
  }
  FrameRequest still;
  still.settle_exposure = true;
  const Frame dark = a.Render(cam, still), legible = b.Render(cam, still);
  const double srgb_mid = 255 * (1.055 * std::pow(0.18, 1 / 2.4) - 0.055);  // 118
  std::printf("earthshine only: centre grey %d at the fixed exposure, %d with auto-exposure (+%.1f stops, %d passes)\n",
              centre(dark), centre(legible), std::log2(legible.stats.exposure_gain), legible.stats.exposure_passes);
  EXPECT_LE(centre(dark), 40);
  EXPECT_NEAR(centre(legible), srgb_mid, 4);
  EXPECT_GT(legible.stats.exposure_gain, 4.0);
  EXPECT_TRUE(legible.radiance.empty()) << "metered on radiance it was not asked for";
  // video: half a stop a frame from the fixed exposure
  Renderer c(&Context(), ae);
  c.SetTerrain(FlatGrid(65, 1.0));
  c.SetIllumination(earthshine);
  double last = 1;
  for (int k = 0; k < 5; ++k) {
    const Frame f = c.Render(cam);
    EXPECT_DOUBLE_EQ(f.stats.exposure_gain, last) << "frame " << k << " was exposed as metered before it";
    EXPECT_NEAR(std::log2(c.exposure_gain() / last), 0.5, 1e-9) << "frame " << k;
    last = c.exposure_gain();
  }
  // sunlit (60 deg up): the ground is brighter than mid grey at the fixed exposure, which it keeps
  Illumination sun;
  sun.sun_dir = Eigen::Vector3d(0.5, 0, std::sqrt(0.75));
  for (Renderer* r : {&a, &b}) r->SetIllumination(sun);
  const Frame fa = a.Render(cam, still), fb = b.Render(cam, still);
  EXPECT_EQ(fa.rgb, fb.rgb);
  EXPECT_DOUBLE_EQ(fb.stats.exposure_gain, 1.0);
}

// A Lambert plane seen from straight above: radiance follows
// E albedo cos(i) / pi within 2 % at every incidence (no shadows to cast).
TEST(Renderer, LambertPlaneFollowsCosineOfIncidence) {
  RendererOptions o;
  o.photometry.model = ReflectanceModel::kLambert;
  o.terrain_bounce = false;
  Renderer r(&Context(), o);
  r.SetTerrain(FlatGrid(65, 1.0));
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(64, 64, 40);
  cam.camera_to_world = LookAt({0, 0, 30}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  for (double inc_deg : {0.0, 20.0, 40.0, 60.0, 75.0, 85.0}) {
    Illumination light;
    const double i = inc_deg * kPi / 180;
    light.sun_dir = Eigen::Vector3d(std::sin(i), 0, std::cos(i));
    light.sun_irradiance = 1361;
    r.SetIllumination(light);
    const Frame f = r.Render(cam, FrameRequest{true, true, false});
    const double expected = 1361 * o.photometry.albedo * std::cos(i) / kPi;
    for (int px : {5, 32, 58}) {
      const double got = f.radiance[static_cast<size_t>(px) * 64 + px];
      EXPECT_NEAR(got, expected, 0.02 * expected) << "incidence " << inc_deg << " pixel " << px;
    }
  }
}

// Seed 000 section IV.B's box-and-plane scene with the Hapke model: the
// opposition highlight at the zero-phase point. The brightness there over
// that of a point 10 deg of phase away, and every sunlit plane pixel,
// against Hapke's equations written above with photometry.json's values.
TEST(Renderer, OppositionHighlightAtZeroPhase) {
  RendererOptions o;
  o.photometry = LoadPhotometry(DefaultPhotometryFile());
  o.photometry.model = ReflectanceModel::kHapke;
  o.terrain_bounce = false;
  const PhotometryValues pv;
  ExpectLoaded(o.photometry, pv);
  Renderer r(&Context(), o);
  r.SetTerrain(FlatGrid(161, 0.25));  // 40 m square
  SceneBox box;
  box.pose.translation() = Eigen::Vector3d(0, 0, 1.0);
  box.size = Eigen::Vector3d(0.6, 0.6, 2.0);  // an astronaut-sized block
  r.SetBoxes({box});
  Illumination light;
  const double elev = 40 * kPi / 180;
  light.sun_dir = Eigen::Vector3d(std::cos(elev), 0, std::sin(elev));
  light.sun_irradiance = 1361;
  r.SetIllumination(light);
  // the viewpoint above the box, as in the paper, so its shadow does not hide the highlight
  const Eigen::Vector3d eye(0, 0, 5);
  const Eigen::Vector3d p0 = eye - light.sun_dir * (eye.z() / light.sun_dir.z());  // zero phase on the plane
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(256, 256, 50);
  cam.camera_to_world = LookAt(eye, p0);
  const Frame f = r.Render(cam, FrameRequest{true, true, true});
  // the point 10 deg of phase away: the view ray turned 10 deg sideways
  const Eigen::Vector3d side = light.sun_dir.cross(Eigen::Vector3d::UnitZ()).cross(light.sun_dir).normalized();
  const Eigen::Vector3d ray1 = Eigen::AngleAxisd(10 * kPi / 180, side) * (-light.sun_dir);
  const Eigen::Vector3d p1 = eye + ray1 * (eye.z() / -ray1.z());
  auto pixel_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = cam.camera_to_world.inverse() * p;
    const int u = static_cast<int>(std::floor(cam.intrinsics.fx * c.x() / c.z() + cam.intrinsics.cx));
    const int v = static_cast<int>(std::floor(cam.intrinsics.fy * c.y() / c.z() + cam.intrinsics.cy));
    SELENE_DEMAND(c.z() > 0 && u >= 0 && u < 256 && v >= 0 && v < 256);  // in view
    return static_cast<size_t>(v) * 256 + u;
  };
  auto model_at = [&](size_t px) {
    const Eigen::Vector3d p(f.position[3 * px], f.position[3 * px + 1], f.position[3 * px + 2]);
    const Eigen::Vector3d v = (eye - p).normalized();
    const double g = std::acos(std::clamp(v.dot(light.sun_dir), -1.0, 1.0));
    return HapkeReference(pv.w, pv.b, pv.B0, pv.h, light.sun_dir.z(), v.z(), g) * light.sun_irradiance;
  };
  const size_t a = pixel_of(p0), b = pixel_of(p1);
  ASSERT_EQ(f.sun_visibility[a], 1.0f);
  ASSERT_EQ(f.sun_visibility[b], 1.0f);
  const double measured = f.radiance[a] / f.radiance[b], analytic = model_at(a) / model_at(b);
  std::printf("opposition: L(0 deg) / L(10 deg) rendered %.6f, Hapke %.6f (%+.1e)\n", measured, analytic,
              measured / analytic - 1);
  // 3.5e-5 apart (printed): the zero-phase pixel carries the shader's
  // single-precision tan(g/2) near g = 0, the scene's largest error
  EXPECT_NEAR(measured / analytic, 1.0, 5e-4);
  EXPECT_GT(analytic, 1.3);  // the surge is there to be seen
  // the brightest sunlit plane pixel is at the zero-phase point (within 2 px)
  size_t brightest = 0;
  double worst = 0;
  std::vector<double> errors;
  for (size_t px = 0; px < f.radiance.size(); ++px) {
    if (std::isnan(f.position[3 * px]) || f.position[3 * px + 2] > 0.01 || f.sun_visibility[px] < 1) continue;
    if (f.radiance[px] > f.radiance[brightest]) brightest = px;
    const double want = model_at(px);
    errors.push_back(std::abs(f.radiance[px] - want) / want);
    worst = std::max(worst, errors.back());
  }
  std::sort(errors.begin(), errors.end());
  std::printf("opposition scene: %zu sunlit plane pixels, relative error p50 %.2e p99 %.2e max %.2e\n", errors.size(),
              errors[errors.size() / 2], errors[errors.size() * 99 / 100], worst);
  // 2.7e-6 at p99, 2.5e-4 at worst (near zero phase), as measured: ten times that
  EXPECT_LT(errors[errors.size() * 99 / 100], 3e-5);
  EXPECT_LT(worst, 2.5e-3);
  EXPECT_LE(std::abs(static_cast<int>(brightest % 256) - static_cast<int>(a % 256)), 2);
  EXPECT_LE(std::abs(static_cast<int>(brightest / 256) - static_cast<int>(a / 256)), 2);
  // and the box casts its shadow: every plane pixel whose ray to the Sun
  // passes through the box (shrunk by 5 cm, clear of the penumbra) is dark
  const auto in_shadow = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d lo(-0.25, -0.25, 0.05), hi(0.25, 0.25, 1.95);
    double t0 = 0, t1 = 1e9;  // slab test of p + t sun_dir against the box
    for (int k = 0; k < 3; ++k) {
      if (light.sun_dir[k] == 0) {
        if (p[k] < lo[k] || p[k] > hi[k]) return false;
        continue;
      }
      double ta = (lo[k] - p[k]) / light.sun_dir[k], tb = (hi[k] - p[k]) / light.sun_dir[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    return t0 <= t1;
  };
  int shadowed = 0, dark = 0;
  for (size_t px = 0; px < f.sun_visibility.size(); ++px) {
    if (std::isnan(f.position[3 * px]) || std::abs(f.position[3 * px + 2]) > 0.01) continue;
    if (!in_shadow({f.position[3 * px], f.position[3 * px + 1], 0.0})) continue;
    ++shadowed;
    dark += f.sun_visibility[px] < 0.5;
  }
  std::printf("box shadow: %d of %d plane pixels inside the analytic shadow are dark\n", dark, shadowed);
  EXPECT_GT(shadowed, 50);  // the shadow is in view
  EXPECT_EQ(dark, shadowed);
}

// Both lunar models on a flat plane against the references above: the Sun
// at four elevations and azimuths, seen from three viewpoints (oblique with
// the Sun behind, so the antisolar point is in view; halfway; straight
// down), every plane pixel's radiance against r(i, e, g) E at that pixel's
// own incidence, emission and phase angles (i 20..70, e 0.6..88, g
// 0.14..132 deg). The shader works in single precision: Hapke agrees to
// 9.0e-7 at p99 and 7.7e-5 at worst (near zero phase, where tan(g/2) is
// taken from cos g), relative. Lunar-Lambert's L(g) takes g in degrees
// from the shader's single-precision acos of cos g, and at high phase its
// negative L drives r through zero, so it is compared as a fraction of a
// Lambert surface of the same albedo under the same Sun (E A cos i / pi):
// 1.6e-4 at p99, 2.3e-4 at worst. About ten times those is allowed, far
// below what a wrong term gives (g in radians, B(g) in tan g, mu0 and mu
// swapped, a sign of the asymmetry: percent to orders of magnitude).
TEST(Renderer, PhotometryFollowsThePublishedEquations) {
  const PhotometryValues pv;
  struct View {
    Eigen::Vector3d eye, target;
  };
  const View views[] = {{{-12, 0, 3}, {2, 0, 0}}, {{-3, -8, 9}, {1, 1, 0}}, {{0, 0, 14}, {0, 0, 0}}};
  const double suns_deg[][2] = {{20, 180}, {45, 0}, {70, 90}, {35, 210}};  // elevation, azimuth from +x
  for (const ReflectanceModel model : {ReflectanceModel::kHapke, ReflectanceModel::kLunarLambert}) {
    const bool hapke = model == ReflectanceModel::kHapke;
    RendererOptions o;
    o.photometry = LoadPhotometry(DefaultPhotometryFile());
    ExpectLoaded(o.photometry, pv);
    o.photometry.model = model;
    o.terrain_bounce = false;
    o.shadows = false;  // a flat plane casts none
    Renderer r(&Context(), o);
    r.SetTerrain(FlatGrid(241, 0.5));  // 120 m square
    std::vector<double> errors;
    double worst = 0, worst_i = 0, worst_e = 0, worst_g = 0;
    double g_lo = 1e9, g_hi = 0, e_lo = 1e9, e_hi = 0;
    for (const auto& sd : suns_deg) {
      const double el = sd[0] * kPi / 180, az = sd[1] * kPi / 180;
      Illumination light;
      light.sun_dir = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      light.sun_irradiance = 1361;
      r.SetIllumination(light);
      for (const View& view : views) {
        Camera cam;
        cam.intrinsics = Intrinsics::FromHorizontalFov(96, 96, 70);
        const bool down = std::abs((view.target - view.eye).normalized().z()) > 0.99;
        cam.camera_to_world = LookAt(view.eye, view.target, down ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ());
        const Frame f = r.Render(cam, FrameRequest{false, true, true});
        for (size_t px = 0; px < f.radiance.size(); ++px) {
          if (std::isnan(f.position[3 * px])) continue;
          const Eigen::Vector3d p(f.position[3 * px], f.position[3 * px + 1], f.position[3 * px + 2]);
          const Eigen::Vector3d v = (view.eye - p).normalized();
          const double mu0 = light.sun_dir.z(), mu = v.z();
          const double g = std::acos(std::clamp(v.dot(light.sun_dir), -1.0, 1.0));
          const double E = light.sun_irradiance;
          const double want = E * (hapke ? HapkeReference(pv.w, pv.b, pv.B0, pv.h, mu0, mu, g)
                                         : LunarLambertReference(pv.albedo, mu0, mu, g));
          const double scale = hapke ? want : E * pv.albedo * mu0 / kPi;
          const double err = std::abs(f.radiance[px] - want) / scale;
          errors.push_back(err);
          if (err > worst) {
            worst = err;
            worst_i = std::acos(mu0);
            worst_e = std::acos(mu);
            worst_g = g;
          }
          g_lo = std::min(g_lo, g);
          g_hi = std::max(g_hi, g);
          e_lo = std::min(e_lo, std::acos(mu));
          e_hi = std::max(e_hi, std::acos(mu));
        }
      }
    }
    ASSERT_GT(errors.size(), 50000u);
    std::sort(errors.begin(), errors.end());
    const double p99 = errors[errors.size() * 99 / 100];
    constexpr double d = 180 / kPi;
    std::printf("%s: %zu pixels, e %.1f..%.1f, g %.2f..%.1f deg; error (%s) p50 %.2e p99 %.2e max %.2e (at i %.1f e "
                "%.1f g %.2f)\n",
                ReflectanceModelName(model), errors.size(), e_lo * d, e_hi * d, g_lo * d, g_hi * d,
                hapke ? "relative" : "of the Lambert radiance", errors[errors.size() / 2], p99, worst, worst_i * d,
                worst_e * d, worst_g * d);
    // the angles the scenes were built to cover
    EXPECT_LT(g_lo * d, 0.5);
    EXPECT_GT(g_hi * d, 120);
    EXPECT_LT(e_lo * d, 2);
    EXPECT_GT(e_hi * d, 80);
    EXPECT_LT(p99, hapke ? 1e-5 : 1.5e-3) << ReflectanceModelName(model);
    EXPECT_LT(worst, hapke ? 1e-3 : 2.5e-3) << ReflectanceModelName(model);
  }
}

// The analytic crater of seed 000 with 4x vertical exaggeration under a low
// Sun: the pixels the renderer shades as shadowed match a CPU ray cast of
// the same (triangulated, exaggerated) heightfield within 2 % of pixels.
TEST(Renderer, CraterShadowsMatchARayCast) {
  const int n = 257;
  const double spacing = 0.5, R = 40, depth = 6, rim = 1.5, exaggeration = 4;
  terrain::HeightGrid g(terrain::GridGeometry{n, n, spacing, spacing, -64, -64});
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double rr = std::hypot(g.geometry().X(i), g.geometry().Y(j)) / R;
      const double z = rr < 1 ? (depth + rim) * rr * rr - depth : rim * std::pow(rr, -3.0);
      g.Set(i, j, static_cast<float>(z));
    }
  }
  RendererOptions o;
  o.terrain.vertical_exaggeration = exaggeration;
  o.lod_tolerance_px = 1e-9;  // every chunk at full resolution: the ray cast sees the same surface
  o.triangle_budget = 1 << 30;
  Renderer r(&Context(), o);
  r.SetTerrain(g);
  Illumination light;
  const double elev = 30 * kPi / 180, az = 20 * kPi / 180;
  light.sun_dir = Eigen::Vector3d(std::cos(elev) * std::cos(az), std::cos(elev) * std::sin(az), std::sin(elev));
  r.SetIllumination(light);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(320, 320, 30);
  cam.camera_to_world = LookAt({0, 0, 400}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  const Frame f = r.Render(cam, FrameRequest{true, true, true});
  // the triangulated surface as drawn (diagonal from post (i, j) to (i+1, j+1))
  auto height = [&](double x, double y) {
    const double fi = g.geometry().I(x), fj = g.geometry().J(y);
    const int i = static_cast<int>(std::floor(fi)), j = static_cast<int>(std::floor(fj));
    if (i < 0 || j < 0 || i >= n - 1 || j >= n - 1) return -1e9;
    const double u = fi - i, v = fj - j;
    const double z00 = g.z(i, j), z10 = g.z(i + 1, j), z01 = g.z(i, j + 1), z11 = g.z(i + 1, j + 1);
    const double z = u >= v ? z00 + u * (z10 - z00) + v * (z11 - z10) : z00 + v * (z01 - z00) + u * (z11 - z01);
    return z * exaggeration;
  };
  const double top = (rim + 0.1) * exaggeration;
  int terrain_px = 0, shadowed = 0, mismatched = 0;
  for (size_t px = 0; px < f.radiance.size(); ++px) {
    if (std::isnan(f.position[3 * px])) continue;
    const Eigen::Vector3d p(f.position[3 * px], f.position[3 * px + 1], f.position[3 * px + 2]);
    bool in_shadow = false;
    for (double t = 0.05; ; t += 0.05) {
      const Eigen::Vector3d q = p + light.sun_dir * t;
      if (q.z() > top) break;
      if (height(q.x(), q.y()) > q.z()) {
        in_shadow = true;
        break;
      }
    }
    const bool rendered = f.sun_visibility[px] < 0.5;
    ++terrain_px;
    shadowed += in_shadow;
    mismatched += rendered != in_shadow;
  }
  const double fraction = static_cast<double>(mismatched) / terrain_px;
  std::printf("crater x4: %d terrain pixels, %d shadowed by the ray cast, %d classified differently (%.3f %%)\n",
              terrain_px, shadowed, mismatched, 100 * fraction);
  EXPECT_GT(shadowed, terrain_px / 50);  // the scene has shadows to compare
  EXPECT_LT(fraction, 0.02);
}

// The LSOS render-based line of sight against the terrain ray on random
// sensor pairs over synthetic terrain (report the agreement; > 99 %).
TEST(Renderer, RenderedLineOfSightAgreesWithTheTerrainRay) {
  terrain::SyntheticParams sp;
  sp.size = 513;
  sp.spacing_m = 1.0;
  sp.seed = 11;
  sp.fbm_rms_m = 2.0;
  sp.rock_density_scale = 0.2;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("selene_render_los_" + std::to_string(getpid()));
  terrain::WriteCache(t.grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 256 << 20);
  terrain::TerrainQuery query(&cache);
  Renderer r(&Context(), RendererOptions{});
  r.SetTerrain(t.grid);  // rocks are in the grid; the small ones are not drawn here
  Random rng(5);
  int agree = 0, both_visible = 0, render_only = 0, ray_only = 0, pairs = 0;
  for (int k = 0; k < 1000; ++k) {
    auto sensor = [&](double height) {
      const double x = rng.Uniform(20, 492), y = rng.Uniform(20, 492);
      return Eigen::Vector3d(x, y, *t.grid.Sample(x, y) + height);
    };
    const Eigen::Vector3d a = sensor(rng.Uniform(1.0, 3.0)), b = sensor(rng.Uniform(1.0, 3.0));
    if ((a - b).norm() < 5) continue;
    ++pairs;
    const bool ray = query.LineOfSight(a, b).visibility == terrain::Visibility::kVisible;
    const bool rendered = r.SightLine(a, b).visible;
    agree += ray == rendered;
    both_visible += ray && rendered;
    render_only += rendered && !ray;
    ray_only += ray && !rendered;
  }
  std::printf("line of sight: %d pairs, agreement %.1f %% (%d visible to both, %d only to the render, %d only to the "
              "ray)\n", pairs, 100.0 * agree / pairs, both_visible, render_only, ray_only);
  EXPECT_GT(both_visible, pairs / 10);
  EXPECT_LT(both_visible, pairs * 9 / 10);
  EXPECT_GT(static_cast<double>(agree) / pairs, 0.99);
  terrain::RemoveCacheFiles(dir);
  std::filesystem::remove_all(dir);
}

terrain::SyntheticTerrain RoughTerrain(int size, uint64_t seed) {
  terrain::SyntheticParams sp;
  sp.size = size;
  sp.spacing_m = 0.5;
  sp.seed = seed;
  sp.fbm_rms_m = 1.5;
  return terrain::GenerateSynthetic(sp);
}

// LOD: the triangle budget holds, chunks behind the camera are culled, and
// a looser tolerance never draws more.
TEST(ChunkedTerrain, SelectionKeepsTheBudgetAndCulls) {
  const terrain::SyntheticTerrain t = RoughTerrain(513, 2);
  ChunkedTerrain mesh(t.grid, TerrainMeshOptions{}, Eigen::Vector3d(128, 128, 0));
  ASSERT_EQ(mesh.chunks().size(), 64u);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(1280, 720, 70);
  cam.camera_to_world = LookAt({0, 0, 5}, {60, 0, 0});  // relative to the origin, looking east
  const Eigen::Matrix4d clip = GlProjection(cam.intrinsics) * GlView(cam.camera_to_world, Eigen::Vector3d::Zero());
  ChunkedTerrain::Selection fine, coarse, tight;
  mesh.Select(clip, {0, 0, 5}, cam.intrinsics.fx, 1.0, 1 << 30, true, &fine);
  mesh.Select(clip, {0, 0, 5}, cam.intrinsics.fx, 4.0, 1 << 30, true, &coarse);
  mesh.Select(clip, {0, 0, 5}, cam.intrinsics.fx, 1.0, 50000, true, &tight);
  EXPECT_GT(fine.culled, 20);  // the western half is behind the camera
  EXPECT_LT(coarse.triangles, fine.triangles);
  EXPECT_LE(tight.triangles, 50000);
  EXPECT_GT(tight.tolerance_px, 1.0);
  EXPECT_LT(fine.triangles, mesh.full_triangles());
  for (size_t k = 1; k < fine.picks.size(); ++k) EXPECT_LE(fine.picks[k - 1].distance, fine.picks[k].distance);
  // every chunk's error grows with its level, and level 0 is exact
  for (const auto& c : mesh.chunks()) {
    EXPECT_EQ(c.error[0], 0.0);
    for (int l = 1; l < mesh.levels(); ++l) EXPECT_GE(c.error[l], c.error[l - 1]);
  }
}

// The same scene and camera twice give the same bytes (batch runs are
// reproducible); a different rover pose gives a different image.
TEST(Renderer, FramesAreReproducibleAndFollowTheRover) {
  const terrain::SyntheticTerrain t = RoughTerrain(257, 4);
  const vehicle::VehicleDescription ler = vehicle::LoadVehicle(selene_test::SourceDir() + "/vehicle/models/ler.yaml");
  Illumination light;
  light.sun_dir = Eigen::Vector3d(0.5, 0.3, 0.4).normalized();
  light.earth_irradiance = 0.1;
  auto render = [&](double x) {
    Renderer r(&Context(), RendererOptions{});
    r.SetTerrain(t.grid, t.rocks);
    MastMount mast;
    mast.head_body = MastHeadFor(ler);
    r.SetRover(ler, mast);
    vehicle::RoverState s;
    s.position = Eigen::Vector3d(x, 64, *t.grid.Sample(x, 64) + ler.cg_height_m);
    r.SetRoverState(s);
    r.SetIllumination(light);
    Camera cam;
    cam.intrinsics = Intrinsics::FromHorizontalFov(160, 120, 60);
    cam.camera_to_world = LookAt({x - 10, 60, s.position.z() + 5}, s.position);
    return r.Render(cam).rgb;
  };
  const auto a = render(60), b = render(60), c = render(62);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

// Real time: the render thread takes the newest snapshot at its rate and
// hands frames to the sink; errors stop it with a message, never the caller.
TEST(RenderThread, RendersTheNewestSnapshotAndReportsErrors) {
  const terrain::SyntheticTerrain t = RoughTerrain(129, 6);
  std::atomic<int64_t> frames{0}, last_tick{-1};
  std::atomic<int> width{0};
  RendererOptions o;
  o.shadow_map_size = 1024;
  {
    RenderThread rt(
        o, 20, [&](Renderer* r) { r->SetTerrain(t.grid); },
        [](const RenderSnapshot& s) {
          Camera cam;
          cam.intrinsics = Intrinsics::FromHorizontalFov(96, 64, 60);
          cam.camera_to_world = LookAt(s.state.position + Eigen::Vector3d(-5, 0, 3), s.state.position);
          return cam;
        },
        [&](const RenderSnapshot& s, const Frame& f) {
          ++frames;
          last_tick = s.tick;
          width = f.width;
        });
    // publish until a few frames have come out (how long that takes depends
    // on the machine's load: the thread runs at nice 10), then one last
    // snapshot, which must reach the sink
    int k = 0;
    auto publish = [&] {
      RenderSnapshot s;
      s.tick = k;
      s.state.position = Eigen::Vector3d(20 + 0.1 * (k % 100), 32, 2);
      s.light.sun_dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
      rt.Publish(s);
      ++k;
    };
    for (; frames.load() < 4 && k < 3000; std::this_thread::sleep_for(std::chrono::milliseconds(10))) publish();
    const int last = k;
    publish();
    for (int n = 0; n < 3000 && last_tick.load() != last; ++n) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    rt.Stop();
    EXPECT_TRUE(rt.error().empty()) << rt.error();
    EXPECT_GE(frames.load(), 4);
    EXPECT_LE(rt.stats().frames, k);   // never more frames than snapshots
    EXPECT_EQ(last_tick.load(), last);  // the newest one reached the sink
    EXPECT_EQ(width.load(), 96);
  }
  RenderThread broken(o, 20, [](Renderer*) { throw Error("no terrain cache at /nowhere"); },
                      [](const RenderSnapshot&) { return Camera{}; }, [](const RenderSnapshot&, const Frame&) {});
  for (int k = 0; k < 200 && broken.running(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(broken.running());
  EXPECT_NE(broken.error().find("/nowhere"), std::string::npos);
}

// The LSOS debug line is drawn on the 8-bit image in green or red, and
// leaves the linear radiance alone.
TEST(Renderer, SightOverlayColoursTheImageOnly) {
  Renderer r(&Context(), RendererOptions{});
  r.SetTerrain(FlatGrid(65, 1.0));
  Illumination light;
  light.sun_dir = Eigen::Vector3d(0.3, 0.1, 0.9).normalized();
  r.SetIllumination(light);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(128, 96, 60);
  cam.camera_to_world = LookAt({0, -20, 10}, {0, 0, 0});
  const Frame plain = r.Render(cam, FrameRequest{true, true, false});
  auto count = [](const Frame& f, uint8_t red, uint8_t green) {
    int n = 0;
    for (size_t k = 0; k < f.rgb.size(); k += 3) n += f.rgb[k] == red && f.rgb[k + 1] == green && f.rgb[k + 2] == 0;
    return n;
  };
  for (bool visible : {true, false}) {
    r.SetSightOverlay(Renderer::SightOverlay{{-10, 0, 2}, {10, 0, 2}, visible});
    const Frame f = r.Render(cam, FrameRequest{true, true, false});
    EXPECT_GT(count(f, visible ? 0 : 255, visible ? 255 : 0), 40) << "visible " << visible;
    EXPECT_EQ(f.radiance, plain.radiance);
  }
  r.SetSightOverlay(std::nullopt);
  EXPECT_EQ(r.Render(cam).rgb, plain.rgb);
}

// The predictive view's path on the ground, as the mast camera sees it
// (2 m up, 20 deg down): a one-pixel line shrinks to a few pixels far off;
// a ribbon 0.3 m wide stays readable, and hidden behind what stands in front.
TEST(Renderer, PathRibbonIsReadableFromTheMast) {
  Renderer r(&Context(), RendererOptions{});
  r.SetTerrain(FlatGrid(129, 0.5));
  Illumination light;
  light.sun_dir = Eigen::Vector3d(0.3, 0.1, 0.9).normalized();
  r.SetIllumination(light);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(320, 240, 60);
  cam.camera_to_world = LookAt({-20, 0, 2}, {-20 + std::cos(0.35), 0, 2 - std::sin(0.35)});
  const auto yellow = [](const Frame& f) {
    int n = 0;
    for (size_t k = 0; k < f.rgb.size(); k += 3) n += f.rgb[k] > 240 && f.rgb[k + 1] > 200 && f.rgb[k + 2] < 20;
    return n;
  };
  Renderer::OverlayLine path;
  path.rgb = Eigen::Vector3f(1.0f, 0.85f, 0.0f);
  for (double x = -17; x <= 10; x += 0.5) path.points.emplace_back(x, 0.1 * x, 0.1);
  r.SetOverlayLines({path});
  const int line = yellow(r.Render(cam));
  path.width_m = 0.3;
  r.SetOverlayLines({path});
  const int ribbon = yellow(r.Render(cam));
  EXPECT_GT(line, 20);
  EXPECT_GT(ribbon, 5 * line);
  EXPECT_GT(ribbon, 320 * 240 / 100);  // over 1 % of the frame
  // a wall between the camera and the path's far half hides that half
  terrain::HeightGrid wall = FlatGrid(129, 0.5);
  for (int j = 0; j < 129; ++j)
    for (int i = 0; i < 129; ++i)
      if (std::abs(wall.geometry().X(i) + 8) < 0.5) wall.Set(i, j, 3.0f);
  r.SetTerrain(wall);
  const int hidden = yellow(r.Render(cam));
  EXPECT_LT(hidden, ribbon);
  EXPECT_GT(hidden, 0);
}

}  // namespace
}  // namespace selene::render
