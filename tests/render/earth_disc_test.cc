// The Earth's disc in the rendered sky: where the ephemeris puts it, its
// angular size from its distance, its lit side towards the Sun with the
// lit fraction of the closed form, behind whatever the scene has in front.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/photometry.h"
#include "selene/render/renderer.h"
#include "selene/runtime/ephemeris.h"
#include "selene/runtime/sim_time.h"

namespace selene::render {
namespace {

GlContext& EarthTestContext() {
  static GlContext ctx;
  ctx.MakeCurrent();
  return ctx;
}

terrain::HeightGrid EarthTestFlatGround(int n, double spacing) {
  terrain::HeightGrid g(terrain::GridGeometry{n, n, spacing, spacing, -0.5 * (n - 1) * spacing, -0.5 * (n - 1) * spacing});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) g.Set(i, j, 0.0f);
  return g;
}

// The lit pixels of a frame (radiance > 0 and no world position: the sky):
// their count, radiance-weighted centroid and farthest distance from c.
struct EarthPixels {
  int count = 0;
  Eigen::Vector2d centroid{0, 0}, lit_centroid{0, 0};
  double max_r = 0;
};

EarthPixels EarthOf(const Frame& f, const Eigen::Vector2d& c) {
  EarthPixels e;
  double sum = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u < f.width; ++u) {
      const size_t i = static_cast<size_t>(v) * f.width + u;
      const float l = f.radiance[i];
      if (!(l > 0) || std::isfinite(f.position[3 * i])) continue;
      const Eigen::Vector2d p(u + 0.5, v + 0.5);
      ++e.count;
      e.lit_centroid += p;
      e.centroid += l * p;
      sum += l;
      e.max_r = std::max(e.max_r, (p - c).norm());
    }
  }
  if (e.count > 0) {
    e.centroid /= sum;
    e.lit_centroid /= e.count;
  }
  return e;
}

// Where a world direction lands in a camera's image.
Eigen::Vector2d EarthTestProject(const Camera& cam, const Eigen::Vector3d& dir_world) {
  const Eigen::Vector3d d = cam.camera_to_world.linear().transpose() * dir_world;
  const Intrinsics& k = cam.intrinsics;
  return {k.fx * d.x() / d.z() + k.cx, k.fy * d.y() / d.z() + k.cy};
}

// A full Earth (lit from behind the camera) off the image centre: its
// disc's centroid where its direction projects, its area pi r^2 for the
// angular radius; a box in front hides the part of the disc behind it.
TEST(EarthDisc, FullEarthSitsWhereItsDirectionProjectsWithItsAngularSize) {
  Renderer r(&EarthTestContext(), RendererOptions{});
  r.SetTerrain(EarthTestFlatGround(65, 1));
  Illumination light;
  light.sun_dir = Eigen::Vector3d(-0.3, -0.8, 0.5).normalized();
  light.earth_dir = Eigen::Vector3d(0.2, 0.9, 0.35).normalized();
  light.earth_sun_dir = -light.earth_dir;  // phase angle 0: the whole disc lit
  light.earth_angular_radius_rad = std::asin(kEarthRadiusKm / 384400.0);
  r.SetIllumination(light);
  Camera cam;
  cam.intrinsics = Intrinsics::FromHorizontalFov(480, 360, 12);
  const Eigen::Vector3d eye(0, 0, 2);
  // the Earth 1.5 deg right and 1 deg up of the image centre
  const Eigen::Vector3d aim =
      Eigen::AngleAxisd(1.5 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()) * light.earth_dir -
      Eigen::Vector3d(0, 0, 1.0 * std::numbers::pi / 180);
  cam.camera_to_world = LookAt(eye, eye + aim);
  FrameRequest req;
  req.radiance = req.positions = true;
  const Frame f = r.Render(cam, req);
  const Eigen::Vector2d c = EarthTestProject(cam, light.earth_dir);
  const double r_px = cam.intrinsics.fx * std::tan(light.earth_angular_radius_rad);
  ASSERT_GT(c.x(), cam.intrinsics.cx + 20);  // off-centre as meant
  ASSERT_LT(c.y(), cam.intrinsics.cy - 10);
  const EarthPixels e = EarthOf(f, c);
  EXPECT_NEAR(e.centroid.x(), c.x(), 0.5);
  EXPECT_NEAR(e.centroid.y(), c.y(), 0.5);
  EXPECT_NEAR(e.count, std::numbers::pi * r_px * r_px, 0.03 * std::numbers::pi * r_px * r_px) << "r " << r_px << " px";
  EXPECT_NEAR(e.max_r, r_px, 1.5);
  // the centre of a full disc faces the Sun: about albedo E / pi there
  const size_t ci = static_cast<size_t>(c.y()) * f.width + static_cast<size_t>(c.x());
  EXPECT_NEAR(f.radiance[ci], kEarthAlbedo * light.sun_irradiance / std::numbers::pi,
              0.02 * kEarthAlbedo * light.sun_irradiance / std::numbers::pi);
  EXPECT_GT(f.rgb[3 * ci], 200);

  // a box 30 m away hides the disc's left half; the right half still shows
  const Eigen::Vector3d towards = light.earth_dir;
  SceneBox box;
  const Eigen::Vector3d right = cam.camera_to_world.linear().col(0);
  box.pose.linear() = LookAt(Eigen::Vector3d::Zero(), towards).linear();
  box.pose.translation() = eye + 30 * towards - right * (0.5 * 30 * 0.2);  // its right edge on the disc's centre
  box.size = Eigen::Vector3d(30 * 0.2, 30 * 0.2, 0.5);
  r.SetBoxes({box});
  const Frame g = r.Render(cam, req);
  const EarthPixels h = EarthOf(g, c);
  EXPECT_NEAR(h.count, 0.5 * e.count, 0.06 * e.count);
  EXPECT_GT(h.lit_centroid.x(), c.x() + 0.3 * r_px);
  const size_t li = static_cast<size_t>(c.y()) * g.width + static_cast<size_t>(c.x() - 0.5 * r_px);
  EXPECT_TRUE(std::isfinite(g.position[3 * li])) << "the box, not the Earth, left of the centre";
}

// The default scenario's sky (70 S 20 E, 2027-01-25T00:00Z, the camera
// pointed at the Earth): the disc where the ephemeris puts it, as large as
// asin(R / distance), lit on the side towards the Sun, its lit fraction
// within 0.03 of (1 + cos psi) / 2 (psi the Sun-Earth-Moon angle, from
// the ephemeris's vectors); the same a week later, near a half Earth.
TEST(EarthDisc, DefaultScenarioEarthHasTheEphemerisPositionSizeAndPhase) {
  const double lat = -70, lon = 20;
  for (const char* utc : {"2027-01-25T00:00:00Z", "2027-02-01T00:00:00Z"}) {
    SCOPED_TRACE(utc);
    const int64_t tai = ParseUtcIso8601(utc);
    const Illumination light = SkyIllumination(tai, lat, lon, 0);
    const MoonEphemeris eph = ComputeMoonEphemeris(tai);
    const Horizontal hz = SiteHorizontal(eph.earth_km, lat, lon, 0);
    // psi at the Earth between the Sun and the Moon's centre
    const Eigen::Vector3d sun(eph.sun_km[0], eph.sun_km[1], eph.sun_km[2]);
    const Eigen::Vector3d earth(eph.earth_km[0], eph.earth_km[1], eph.earth_km[2]);
    const double cos_psi = (sun - earth).normalized().dot(-earth.normalized());
    const double lit_fraction = 0.5 * (1 + cos_psi);
    // the direction the renderer was given is the ephemeris's
    const double el = hz.elevation_deg * std::numbers::pi / 180, az = hz.azimuth_deg * std::numbers::pi / 180;
    const Eigen::Vector3d enu(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
    EXPECT_GT(light.earth_dir.dot(enu), std::cos(1e-5));
    const double radius = std::asin(kEarthRadiusKm / hz.distance_km);
    EXPECT_NEAR(light.earth_angular_radius_rad, radius, 1e-6);

    Renderer r(&EarthTestContext(), RendererOptions{});
    r.SetTerrain(EarthTestFlatGround(65, 1));
    r.SetIllumination(light);
    Camera cam;
    cam.intrinsics = Intrinsics::FromHorizontalFov(400, 400, 6);
    const Eigen::Vector3d eye(0, 0, 2);
    cam.camera_to_world = LookAt(eye, eye + enu);
    FrameRequest req;
    req.radiance = req.positions = true;
    const Frame f = r.Render(cam, req);
    if (std::string(utc).starts_with("2027-01-25"))
      WriteImage(std::filesystem::path(::testing::TempDir()) / "earth_default_scenario.png", f);
    const Eigen::Vector2d c = EarthTestProject(cam, enu);
    EXPECT_NEAR(c.x(), 200, 1e-6);
    const double r_px = cam.intrinsics.fx * std::tan(radius);
    const EarthPixels e = EarthOf(f, c);
    ASSERT_GT(e.count, 50);
    EXPECT_NEAR(e.max_r, r_px, 1.5) << "the lit limb lies on the disc's edge";
    const double fraction = e.count / (std::numbers::pi * r_px * r_px);
    EXPECT_NEAR(fraction, lit_fraction, 0.03) << "psi " << std::acos(cos_psi) * 180 / std::numbers::pi << " deg";
    // the lit side: from the centre towards where the Sun's direction (seen
    // from the Earth) points across the image
    // (the site's east, north, up axes in the body-fixed frame)
    const double la = lat * std::numbers::pi / 180, lo = lon * std::numbers::pi / 180;
    Eigen::Matrix3d enu_of;  // rows: east, north, up
    enu_of.row(0) << -std::sin(lo), std::cos(lo), 0;
    enu_of.row(1) << -std::sin(la) * std::cos(lo), -std::sin(la) * std::sin(lo), std::cos(la);
    enu_of.row(2) << std::cos(la) * std::cos(lo), std::cos(la) * std::sin(lo), std::sin(la);
    const Eigen::Vector3d to_sun_cam = cam.camera_to_world.linear().transpose() * (enu_of * (sun - earth).normalized());
    const Eigen::Vector2d sun_side = to_sun_cam.head<2>().normalized();
    const Eigen::Vector2d lit_side = (e.lit_centroid - c).normalized();
    EXPECT_GT(lit_side.dot(sun_side), std::cos(5 * std::numbers::pi / 180));
  }
}

}  // namespace
}  // namespace selene::render
