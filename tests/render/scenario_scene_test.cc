// Every shipped scenario, rendered as its operator sees it: the mast camera
// at the scenario's start, through the one scene path every rendering
// command takes (selene/render/scene.h), must show the terrain the physics
// drives on. Two measures, each checked against a flat plane so that the
// test can fail: texture in the centre of the frame (a flat grey plane has
// almost none), and the rendered world position of sample pixels lying on
// the physics' terrain (vehicle::ScenarioTerrainCache, as Mission opens it)
// within one post. The binary is checked too: `selene render` of each
// scenario writes the library's frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "session/assets.h"
#include "session/scenario_schema.h"
#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/render_params.h"
#include "selene/render/scene.h"
#include "selene/runtime/config.h"
#include "selene/runtime/runtime_params.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/sight.h"
#include "selene/vehicle/traverse.h"
#include "support.h"

namespace selene {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ShippedScenarios() {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(selene_test::SourceDir()) / "tools/scenarios"))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Shading detail on the ground: the mean absolute deviation of each pixel's
// grey level from the mean of its row, over pixels on the ground (rendered
// position known, farther than 3 m from the rover so that its own deck is
// left out) in the central half of the columns. A flat plane's shading
// changes from row to row (the view angle), hardly along a row; relief
// changes it along rows. rgb is grey in all three channels.
double GroundTexture(const render::Frame& f, const Eigen::Vector3d& rover) {
  double sum = 0;
  int64_t n = 0;
  for (int j = 0; j < f.height; ++j) {
    std::vector<int> row;
    for (int i = f.width / 4; i < 3 * f.width / 4; ++i) {
      const size_t k = static_cast<size_t>(j) * f.width + i;
      const float* p = &f.position[3 * k];
      if (std::isfinite(p[0]) && std::hypot(p[0] - rover.x(), p[1] - rover.y()) > 3.0) row.push_back(f.rgb[3 * k]);
    }
    if (row.size() < 8) continue;
    double mean = 0;
    for (const int g : row) mean += g;
    mean /= static_cast<double>(row.size());
    for (const int g : row) sum += std::abs(g - mean);
    n += static_cast<int64_t>(row.size());
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

struct DepthAgreement {
  int64_t samples = 0, agree = 0;
};
// Every 8th pixel on the ground (as above) and away from the habitat: does
// its rendered point lie on the terrain within tolerance_m?
DepthAgreement CompareDepth(const render::Frame& f, const Eigen::Vector3d& rover,
                            const std::optional<Eigen::Vector3d>& habitat, terrain::TerrainQuery* q,
                            double tolerance_m) {
  DepthAgreement d;
  for (int j = 0; j < f.height; j += 8)
    for (int i = 0; i < f.width; i += 8) {
      const float* p = &f.position[3 * (static_cast<size_t>(j) * f.width + i)];
      if (!std::isfinite(p[0]) || std::hypot(p[0] - rover.x(), p[1] - rover.y()) < 3.0) continue;
      if (habitat && std::hypot(p[0] - habitat->x(), p[1] - habitat->y()) < 15.0) continue;
      const double h = q ? q->Height(p[0], p[1]).value_or(1e9) : 0.0;
      ++d.samples;
      d.agree += std::abs(p[2] - h) <= tolerance_m;
    }
  return d;
}

class ShippedScenario : public testing::TestWithParam<std::string> {};

// A scenario's mast-camera frame at its start through the one scene path
// (terrain null: a flat plane), a still as selene render meters it.
struct MastView {
  render::Frame frame;
  vehicle::RoverState state;
  render::RenderScene scene;
};
MastView RenderMastView(render::GlContext* ctx, const vehicle::MissionParams& mp, const render::RenderParams& rp,
                        terrain::TerrainQuery* q, int64_t tai_ns, render::FrameRequest req) {
  const double x = mp.traverse_params.start_x, y = mp.traverse_params.start_y;
  MastView v;
  v.scene = render::LoadRenderScene(mp, rp, q, x, y, tai_ns);
  v.state = render::StandingRover(q, &*v.scene.vehicle, x, y, mp.rover_start_yaw_rad);
  render::Renderer r(ctx, rp.renderer);
  render::ApplyRenderScene(v.scene, rp, &r);
  r.SetRoverState(v.state);
  r.SetIllumination(v.scene.light);
  render::RenderParams cam_params = rp;
  cam_params.mast.head_body = render::MastHeadFor(*v.scene.vehicle);
  req.settle_exposure = true;
  v.frame = r.Render(render::ScenarioCamera(cam_params, v.state), req);
  return v;
}

TEST_P(ShippedScenario, MastCameraShowsThePhysicsTerrain) {
  const fs::path file = fs::path(selene_test::SourceDir()) / "tools/scenarios" / (GetParam() + ".yaml");
  const fs::path cache = selene_test::TempDir("cache");
  const std::vector<std::string> sets = {"terrain.synthetic.cache_root=" + cache.string()};
  const Config config = LoadConfig(session::ScenarioSchema(), file, sets);
  // with assets: the first rover's start and heading (as selene render shows it)
  const vehicle::MissionParams mp = session::ScenarioMissionParams(config);
  render::RenderParams rp = render::RenderParamsFromConfig(config);
  rp.camera = "mast";
  const double hfov = 2 * std::atan(0.5 * rp.intrinsics.width / rp.intrinsics.fx);
  rp.intrinsics = render::Intrinsics::FromHorizontalFov(320, 240, hfov * 180 / M_PI);
  const int64_t tai_ns = RuntimeParamsFromConfig(config).epoch_tai_ns;

  // the physics' terrain, opened as Mission opens it
  const fs::path physics_cache = vehicle::ScenarioTerrainCache(mp);
  std::unique_ptr<terrain::TileCache> physics_tiles;
  std::unique_ptr<terrain::TerrainQuery> physics;
  if (!physics_cache.empty()) {
    physics_tiles = std::make_unique<terrain::TileCache>(physics_cache, 256LL << 20);
    physics = std::make_unique<terrain::TerrainQuery>(physics_tiles.get());
  }

  render::GlContext ctx;
  const auto draw = [&](bool flat) {
    const render::SceneTerrain t = render::OpenSceneTerrain(mp);
    MastView v = RenderMastView(&ctx, mp, rp, flat ? nullptr : t.query.get(), tai_ns, render::FrameRequest{true, false, true});
    struct Out {
      render::Frame frame;
      vehicle::RoverState state;
      std::optional<Eigen::Vector3d> habitat;
      double spacing;
    };
    return Out{std::move(v.frame), v.state, v.scene.habitat, v.scene.grid.geometry().spacing_x};
  };

  const auto shown = draw(false);
  const auto flat = draw(true);
  const double texture = GroundTexture(shown.frame, shown.state.position);
  const double flat_texture = GroundTexture(flat.frame, flat.state.position);
  const DepthAgreement depth = CompareDepth(shown.frame, shown.state.position, shown.habitat, physics.get(),
                                            std::max(0.05, shown.spacing));
  std::printf("%s: terrain %s; ground texture %.2f grey levels (flat plane %.2f); %lld of %lld samples on the "
              "physics' terrain within %.2f m\n",
              GetParam().c_str(), physics_cache.empty() ? "flat" : physics_cache.filename().c_str(), texture,
              flat_texture, static_cast<long long>(depth.agree), static_cast<long long>(depth.samples),
              std::max(0.05, shown.spacing));
  ASSERT_GT(depth.samples, 100) << "the mast camera sees too little ground to judge";
  EXPECT_GE(depth.agree, 0.95 * static_cast<double>(depth.samples)) << "the rendered ground is not the physics' terrain";
  if (physics) {
    // Texture alone cannot judge every terrain: the Shackleton analog's
    // 64 m posts are smooth at the mast camera's scale, and so is the field
    // trial's plain. The depth check below tells them from a flat plane. The
    // default scenario, the first thing a user sees, must show its craters
    // and rocks.
    if (GetParam() == "default") {
      EXPECT_GT(texture, 1.5 * flat_texture + 1.0) << "the default scenario's frame shows no more detail than a flat plane";
    }
    const DepthAgreement flat_depth = CompareDepth(flat.frame, flat.state.position, flat.habitat, physics.get(),
                                                   std::max(0.05, shown.spacing));
    EXPECT_LT(flat_depth.agree, 0.5 * static_cast<double>(flat_depth.samples))
        << "a flat plane passes the depth check: the terrain here is too flat to tell";
  }

  // the binary: selene render of the scenario, on the same cache
  const fs::path png = selene_test::TempPath(GetParam() + ".png");
  const std::string cmd = selene_test::SeleneBinary() + " render " + file.string() + " --camera mast --size 320x240" +
                          " --set terrain.synthetic.cache_root=" + cache.string() + " --json --out " + png.string() +
                          " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  ASSERT_EQ(pclose(pipe), 0) << out;
  const auto j = nlohmann::json::parse(out.substr(out.find('{')));
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty()) << png;
  ASSERT_EQ(img.cols * 3, static_cast<int>(shown.frame.width) * 3);
  // the binary's image is the library's frame (same path, same pixels)
  int64_t differ = 0;
  for (int jy = 0; jy < img.rows; ++jy)
    for (int i = 0; i < img.cols; ++i) {
      const int a = img.at<uint8_t>(jy, i);
      differ += std::abs(a - shown.frame.rgb[3 * (static_cast<size_t>(jy) * shown.frame.width + i)]) > 8;
    }
  EXPECT_LT(differ, img.rows * img.cols / 20) << "selene render drew another scene than the library's scene path";
}

// The default scenario's Sun is 13 deg up: its shadows as the mast camera
// shows them, with the level of detail on, against a ray cast toward the
// Sun over the physics' own terrain from the rendered position of every
// third ground pixel within 40 m. The static shadow map's casters are a
// coarser mesh than the ground near the camera; without the lookup raised
// by both meshes' LOD errors (render/src/shaders.h, StaticVisibility) that
// ground shadowed itself in bands ("acne", measured with a quarter of the
// casters' triangles and every pixel): 22.7 % of it rendered in shadow
// where the ray reaches the Sun, against 2.5 % with it (the rest: the small
// rocks' shadows, drawn as meshes the heights do not hold, and shadow
// edges). The lookup also loses shadows the ray finds (40 % of them, 28 %
// without it): the micro-relief under a normal offset of a few texels.
TEST(DefaultScenario, SunShadowsMatchARayCastOverThePhysicsTerrain) {
  const fs::path file = fs::path(selene_test::SourceDir()) / "tools/scenarios/default.yaml";
  const fs::path cache = selene_test::TempDir("cache");
  const Config config = LoadConfig(session::ScenarioSchema(), file, {"terrain.synthetic.cache_root=" + cache.string()});
  const vehicle::MissionParams mp = vehicle::MissionParamsFromConfig(config);
  const render::RenderParams rp = render::RenderParamsFromConfig(config);
  const double x = mp.traverse_params.start_x, y = mp.traverse_params.start_y;
  render::GlContext ctx;
  const render::SceneTerrain t = render::OpenSceneTerrain(mp);
  ASSERT_NE(t.query, nullptr);
  const MastView v = RenderMastView(&ctx, mp, rp, t.query.get(), RuntimeParamsFromConfig(config).epoch_tai_ns,
                                    render::FrameRequest{true, true, true});
  const render::Frame& f = v.frame;
  const render::RenderScene& scene = v.scene;
  const Eigen::Vector3d sun = scene.light.sun_dir;
  ASSERT_GT(sun.z(), 0.1);
  // a ray above the terrain's highest post can no longer be blocked: the
  // march ends there (exact; it once went the whole 150 m every time)
  ASSERT_NE(t.tiles, nullptr);
  const double top_z = t.tiles->index().max_z;
  int ground = 0, shadowed = 0, false_shadow = 0, false_light = 0;
  for (size_t px = 0; px < f.sun_visibility.size(); px += 3) {
    if (std::isnan(f.position[3 * px])) continue;
    const Eigen::Vector3d p(f.position[3 * px], f.position[3 * px + 1], f.position[3 * px + 2]);
    if (std::hypot(p.x() - x, p.y() - y) > 40) continue;
    const std::optional<double> h = t.query->Height(p.x(), p.y());
    if (!h || std::abs(*h - p.z()) > 0.05) continue;  // not the terrain (the rover, the habitat, a rock mesh)
    bool in_shadow = false;
    for (double s = 0.05; s < 150 && !in_shadow; s += 0.1) {
      const Eigen::Vector3d q = Eigen::Vector3d(p.x(), p.y(), *h + 0.02) + sun * s;
      if (q.z() > top_z) break;
      const std::optional<double> hq = t.query->Height(q.x(), q.y());
      if (!hq) break;
      in_shadow = *hq > q.z();
    }
    const bool rendered = f.sun_visibility[px] < 0.5;
    ++ground;
    shadowed += in_shadow;
    false_shadow += rendered && !in_shadow;
    false_light += !rendered && in_shadow;
  }
  std::printf("default scenario, Sun %.1f deg up: %d ground pixels within 40 m, %d in shadow by the ray cast; "
              "rendered in shadow but lit %d (%.2f %%), rendered lit but in shadow %d (%.0f %% of the shadows)\n",
              std::asin(sun.z()) * 180 / M_PI, ground, shadowed, false_shadow, 100.0 * false_shadow / ground,
              false_light, 100.0 * false_light / std::max(1, shadowed));
  ASSERT_GT(ground, 20000);
  EXPECT_GT(shadowed, ground / 100);  // there are shadows to compare
  EXPECT_LT(false_shadow, ground / 20);
  EXPECT_LT(false_light, shadowed / 2);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenario, testing::ValuesIn(ShippedScenarios()),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace selene

namespace selene {
namespace {

// The relay scenario's three sight lines at the rovers' goals, by the LSOS
// render-based check and by the terrain ray the run's links use: the
// habitat's antenna cannot see the crater floor, the relay on the rim sees
// both the habitat and the floor.
TEST(RelayCraterScenario, RenderedSightAgreesWithTheRunsTerrainRay) {
  const fs::path dir = fs::path(selene_test::SourceDir()) / "tools/scenarios";
  const fs::path cache = selene_test::TempDir("cache");
  const Config config = LoadConfig(session::ScenarioSchema(), dir / "relay_crater.yaml",
                                   {"terrain.synthetic.cache_root=" + cache.string()});
  vehicle::MissionParams mp = vehicle::MissionParamsFromConfig(config);
  mp.comms = false;  // the terrain alone occludes here, as it does for the ray
  const render::RenderParams rp = render::RenderParamsFromConfig(config);
  const render::SceneTerrain t = render::OpenSceneTerrain(mp);
  ASSERT_TRUE(t.query);
  const std::vector<vehicle::Waypoint> ridge = vehicle::LoadWaypoints(dir / "relay_crater_ridge.csv");
  const std::vector<vehicle::Waypoint> floor = vehicle::LoadWaypoints(dir / "relay_crater_floor.csv");
  const auto antenna = [&](double x, double y, double h) {
    return Eigen::Vector3d(x, y, *t.query->Height(x, y) + h);
  };
  // as the scenario places them: the habitat's antenna 4 m up, the rovers' 2 m
  const Eigen::Vector3d hab = antenna(40, -90, 4);
  const Eigen::Vector3d relay = antenna(ridge.back().x, ridge.back().y, mp.rover_antenna_height_m);
  const Eigen::Vector3d crater = antenna(floor.back().x, floor.back().y, mp.rover_antenna_height_m);
  render::GlContext ctx;
  render::Renderer r(&ctx, rp.renderer);
  render::ApplyRenderScene(render::LoadRenderScene(mp, rp, t.query.get(), 0, -85, RuntimeParamsFromConfig(config).epoch_tai_ns), rp, &r);
  const auto ray = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return vehicle::AntennaLineOfSight(t.query.get(), a, b, mp.comms_clearance_m, mp.body_radius_m) ==
           terrain::Visibility::kVisible;
  };
  EXPECT_FALSE(r.SightLine(hab, crater).visible);
  EXPECT_FALSE(ray(hab, crater));
  EXPECT_TRUE(r.SightLine(relay, crater).visible);
  EXPECT_TRUE(ray(relay, crater));
  EXPECT_TRUE(r.SightLine(relay, hab).visible);
  EXPECT_TRUE(ray(relay, hab));
  // both ways
  EXPECT_FALSE(r.SightLine(crater, hab).visible);
  EXPECT_TRUE(r.SightLine(crater, relay).visible);
}

}  // namespace
}  // namespace selene
