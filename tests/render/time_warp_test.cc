// The time warp (time_warp.h): a full render reprojected by its depth to a
// nearby pose against a full render at that pose, by SSIM; the depth the
// renderer reads back; the identity warp; the sky under a pure rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>
#include <string>

#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/image_metrics.h"
#include "selene/render/renderer.h"
#include "selene/render/time_warp.h"
#include "selene/runtime/check.h"
#include "selene/terrain/synthetic.h"
#include "selene/vehicle/vehicle_description.h"
#include "support.h"

namespace selene::render {
namespace {

GlContext& WarpTestContext() {
  static GlContext ctx;
  ctx.MakeCurrent();
  return ctx;
}

// 128 m of rough ground with craters and rocks, the rover on it, a 15 deg Sun.
struct WarpTestScene {
  terrain::SyntheticTerrain ground;
  vehicle::VehicleDescription ler;
  MastMount mast;
  std::unique_ptr<Renderer> r;
  WarpTestScene() {
    terrain::SyntheticParams sp;
    sp.size = 257;
    sp.spacing_m = 0.5;
    sp.seed = 7;
    sp.fbm_rms_m = 1.0;
    ground = terrain::GenerateSynthetic(sp);
    ler = vehicle::LoadVehicle(selene_test::SourceDir() + "/vehicle/models/ler.yaml");
    r = std::make_unique<Renderer>(&WarpTestContext(), RendererOptions{});
    r->SetTerrain(ground.grid, ground.rocks);
    mast.head_body = MastHeadFor(ler);
    r->SetRover(ler, mast);
    Illumination light;
    const double el = 15 * std::numbers::pi / 180, az = 2.2;
    light.sun_dir = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    light.earth_dir = Eigen::Vector3d(1, 0.1, 0.12).normalized();  // low in the east: in view
    light.earth_sun_dir = light.sun_dir;
    light.earth_angular_radius_rad = 0.0166;
    light.earth_irradiance = 0.05;
    r->SetIllumination(light);
  }
  // the mast camera of the rover standing at (x, y) heading yaw, and its frame
  Camera CameraAt(double x, double y, double yaw, const Intrinsics& k) const {
    vehicle::RoverState s;
    s.position = Eigen::Vector3d(x, y, ground.grid.Sample(x, y).value_or(0) + ler.cg_height_m);
    s.yaw = yaw;
    r->SetRoverState(s);
    Camera cam;
    cam.intrinsics = k;
    cam.camera_to_world = MastCameraPose(s, mast);
    return cam;
  }
  Frame Render(const Camera& cam, bool depth) const {
    FrameRequest req;
    req.depth = depth;
    return r->Render(cam, req);
  }
};

// A frame's rgb only (Ssim reads nothing else).
double FrameSsim(const Frame& a, const Frame& b) { return Ssim(a, b); }

TEST(TimeWarp, DepthIsTheDistanceAlongTheOpticalAxis) {
  Renderer r(&WarpTestContext(), RendererOptions{});
  terrain::HeightGrid g(terrain::GridGeometry{65, 65, 1, 1, -32, -32});
  for (int j = 0; j < 65; ++j)
    for (int i = 0; i < 65; ++i) g.Set(i, j, 0.0f);
  r.SetTerrain(g);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(160, 120, 60);
  cam.camera_to_world = LookAt({0, 0, 10}, {0, 0.001, 0});  // straight down, 10 m up
  FrameRequest req;
  req.depth = true;
  const Frame f = r.Render(cam, req);
  ASSERT_EQ(f.depth.size(), 160u * 120u);
  for (float z : f.depth) EXPECT_NEAR(z, 10.0, 0.01);
  // the horizon: sky above, at infinity
  cam.camera_to_world = LookAt({0, 0, 2}, {30, 0, 2});
  const Frame h = r.Render(cam, req);
  EXPECT_TRUE(std::isinf(h.depth[5 * 160 + 80]));
  const float below = h.depth[115 * 160 + 80];  // ground 2 m below: z = 2 / tan(angle below the axis)
  const double angle = std::atan((115.5 - 60) / cam.intrinsics.fy);
  EXPECT_NEAR(below, 2 / std::tan(angle), 0.01 * 2 / std::tan(angle));
}

TEST(TimeWarp, IdentityGivesTheSourceBack) {
  WarpTestScene s;
  const Intrinsics k = Intrinsics::FromHorizontalFov(320, 180, 70);
  const Camera cam = s.CameraAt(40, 64, 0.1, k);
  const Frame src = s.Render(cam, true);
  TimeWarp warp;
  Frame out;
  WarpStats st;
  warp.Warp(src, cam, cam, &out, &st);
  EXPECT_EQ(out.rgb, src.rgb);
  EXPECT_EQ(st.holes, 0);
  EXPECT_DOUBLE_EQ(st.covered_fraction, 1.0);
  Frame no_depth = src;
  no_depth.depth.clear();
  EXPECT_THROW(warp.Warp(no_depth, cam, cam, &out), Error);
}

// 0.1 s of driving at 1 m/s with a 15 deg/s turn: the newest full render
// warped to the new pose is closer to the full render there than the
// unwarped frame (the goal), and close in absolute terms.
TEST(TimeWarp, WarpToANearbyPoseBeatsTheUnwarpedFrame) {
  WarpTestScene s;
  const Intrinsics k = Intrinsics::FromHorizontalFov(640, 360, 70);
  const double x0 = 40, y0 = 64, yaw0 = 0.1;
  const double yaw1 = yaw0 + 1.5 * std::numbers::pi / 180;
  const double x1 = x0 + 0.1 * std::cos(yaw0), y1 = y0 + 0.1 * std::sin(yaw0);
  const Camera a = s.CameraAt(x0, y0, yaw0, k);
  const Frame src = s.Render(a, true);
  const Camera b = s.CameraAt(x1, y1, yaw1, k);
  const Frame truth = s.Render(b, false);
  TimeWarp warp;
  Frame warped;
  WarpStats st;
  warp.Warp(src, a, b, &warped, &st);
  const double ssim_warped = FrameSsim(warped, truth), ssim_stale = FrameSsim(src, truth);
  const std::filesystem::path dir = ::testing::TempDir();
  WriteImage(dir / "warp_source.png", src);
  WriteImage(dir / "warp_truth.png", truth);
  WriteImage(dir / "warp_warped.png", warped);
  RecordProperty("ssim_warped", std::to_string(ssim_warped));
  RecordProperty("ssim_unwarped", std::to_string(ssim_stale));
  std::cout << "SSIM warped " << ssim_warped << ", unwarped " << ssim_stale << ", covered " << st.covered_fraction
            << ", holes " << st.holes << " in " << st.fill_rings << " rings\n";
  EXPECT_GT(ssim_warped, ssim_stale + 0.05);
  EXPECT_GT(ssim_warped, 0.85);
  EXPECT_GT(st.covered_fraction, 0.9);
}

// A pure turn of the camera: the sky and the Earth's disc move as the
// rotation says, wherever their depth is infinite.
TEST(TimeWarp, PureRotationMovesTheEarthAsTheRotationSays) {
  Renderer r(&WarpTestContext(), RendererOptions{});
  terrain::HeightGrid g(terrain::GridGeometry{65, 65, 1, 1, -32, -32});
  for (int j = 0; j < 65; ++j)
    for (int i = 0; i < 65; ++i) g.Set(i, j, 0.0f);
  r.SetTerrain(g);
  Illumination light;
  light.sun_dir = Eigen::Vector3d(0, -1, 0.3).normalized();
  light.earth_dir = Eigen::Vector3d(1, 0.1, 0.4).normalized();
  light.earth_sun_dir = Eigen::Vector3d(-1, 0, 0);  // a full Earth
  light.earth_angular_radius_rad = 0.0166;
  r.SetIllumination(light);
  Camera a;
  a.intrinsics = Intrinsics::FromHorizontalFov(480, 270, 50);
  const Eigen::Vector3d eye(0, 0, 3);
  a.camera_to_world = LookAt(eye, eye + Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()) * light.earth_dir);
  Camera b = a;
  b.camera_to_world = LookAt(eye, eye + Eigen::AngleAxisd(-0.05, Eigen::Vector3d::UnitZ()) * light.earth_dir);
  FrameRequest req;
  req.depth = true;
  const Frame src = r.Render(a, req);
  const Frame truth = r.Render(b);
  TimeWarp warp;
  Frame warped;
  warp.Warp(src, a, b, &warped);
  // the bright disc's centroid in both
  const auto centroid = [](const Frame& f) {
    Eigen::Vector2d c(0, 0);
    double n = 0;
    for (int v = 0; v < f.height; ++v)
      for (int u = 0; u < f.width; ++u)
        if (f.rgb[3 * (static_cast<size_t>(v) * f.width + u)] > 60) {
          c += Eigen::Vector2d(u, v);
          ++n;
        }
    return n > 0 ? Eigen::Vector2d(c / n) : Eigen::Vector2d(-1, -1);
  };
  const Eigen::Vector2d ct = centroid(truth), cw = centroid(warped), cs = centroid(src);
  ASSERT_GT(ct.x(), 0);
  ASSERT_GT(std::abs(cs.x() - ct.x()), 20) << "the turn moves the Earth across the image";
  EXPECT_NEAR(cw.x(), ct.x(), 1.0);
  EXPECT_NEAR(cw.y(), ct.y(), 1.0);
}

}  // namespace
}  // namespace selene::render
