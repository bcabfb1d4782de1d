// Golden-scene and behaviour tests of the renderer on Mesa's llvmpipe (or a
// GPU's EGL where one exists). Tolerances are stated per test.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/gl_program.h"
#include "selene/render/photometry.h"
#include "selene/render/renderer.h"
#include "selene/runtime/check.h"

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

TEST(GlContext, OpensHeadlessGl45) {
  GlContext& ctx = Context();
  EXPECT_FALSE(ctx.renderer().empty());
  EXPECT_NE(ctx.version().find("4.5"), std::string::npos) << ctx.version();
  std::printf("EGL platform %s, GL_RENDERER %s, GL_VERSION %s\n", ctx.platform().c_str(), ctx.renderer().c_str(),
              ctx.version().c_str());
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

}  // namespace
}  // namespace selene::render
