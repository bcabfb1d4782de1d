#include "selene/render/render_params.h"

#include "selene/runtime/check.h"

namespace selene::render {

void AddRenderSchema(Schema* s) {
  s->AddBool("render.enabled", false, "render the camera view while running (its own thread in real time)");
  s->AddDouble("render.rate_hz", 10, 0.1, 120, "Hz", "camera frame rate, in simulation time");
  s->AddInt("render.width", 640, 16, 8192, "px", "image width");
  s->AddInt("render.height", 480, 16, 8192, "px", "image height");
  s->AddDouble("render.hfov_deg", 60, 1, 170, "deg", "horizontal field of view (square pixels, centred)");
  s->AddEnum("render.camera", "mast", {"mast", "chase"}, "mast: the rover's mast camera; chase: behind and above it");
  s->AddDouble("render.mast_pan_deg", 0, -180, 180, "deg", "mast head pan, + to the left");
  s->AddDouble("render.mast_tilt_deg", -20, -90, 90, "deg", "mast head tilt, + up");
  s->AddEnum("render.reflectance", "hapke", {"lambert", "lunar_lambert", "hapke"},
             "regolith reflectance model (render/include/selene/render/photometry.h)");
  s->AddPath("render.photometry_file", PathKind::kInputFile, "albedo and Hapke parameters (JSON); empty: render/data/photometry.json");
  s->AddBool("render.shadows", true, "Sun shadows (shadow maps)");
  s->AddBool("render.soft_shadows", false, "penumbrae from the Sun's 0.53 deg disc");
  s->AddInt("render.shadow_map_size", 4096, 256, 16384, "texels", "static shadow map, texels a side");
  s->AddDouble("render.window_m", 1024, 16, 20000, "m", "terrain square drawn about the start, metres a side");
  s->AddInt("render.save_every", 0, 0, 1000000, "", "write every Nth frame to OUT/frames as PNG (0: none)");
  s->AddBool("render.headlights", false, "the rover's two headlights");
  s->AddBool("render.auto_exposure", true,
             "meter each view like a navigation camera: the lit ground's median to mid grey, only ever brighter than "
             "the fixed exposure (twice a sunlit surface's radiance as white), by at most render.auto_exposure_max_stops");
  s->AddDouble("render.auto_exposure_max_stops", 10, 0, 24, "stops", "the most auto-exposure brightens a dark view");
  s->AddDouble("render.predicted_display_hz", 30, 0, 120, "Hz",
               "selene drive: the predicted view's displayed rate, the newest full render (at render.rate_hz) "
               "time-warped by its depth to the newest predicted pose (render/include/selene/render/time_warp.h); "
               "0: full renders only");
}

RenderParams RenderParamsFromConfig(const Config& c) {
  RenderParams p;
  p.enabled = c.GetBool("render.enabled");
  p.rate_hz = c.GetDouble("render.rate_hz");
  p.intrinsics = Intrinsics::FromHorizontalFov(static_cast<int>(c.GetInt("render.width")),
                                               static_cast<int>(c.GetInt("render.height")), c.GetDouble("render.hfov_deg"));
  p.camera = c.GetString("render.camera");
  p.mast.pan_rad = c.GetDouble("render.mast_pan_deg") * M_PI / 180;
  p.mast.tilt_rad = c.GetDouble("render.mast_tilt_deg") * M_PI / 180;
  const std::string& file = c.GetString("render.photometry_file");
  const std::filesystem::path photometry =
      file.empty() ? DefaultPhotometryFile()
      : std::filesystem::path(file).is_absolute() ? std::filesystem::path(file)
                                                  : std::filesystem::path(c.source()).parent_path() / file;
  p.renderer.photometry = LoadPhotometry(photometry);
  p.renderer.photometry.model = ParseReflectanceModel(c.GetString("render.reflectance"));
  p.renderer.shadows = c.GetBool("render.shadows");
  p.renderer.soft_shadows = c.GetBool("render.soft_shadows");
  p.renderer.shadow_map_size = static_cast<int>(c.GetInt("render.shadow_map_size"));
  p.window_m = c.GetDouble("render.window_m");
  p.predicted_display_hz = c.GetDouble("render.predicted_display_hz");
  p.save_every = c.GetInt("render.save_every");
  p.headlights = c.GetBool("render.headlights");
  p.renderer.auto_exposure = c.GetBool("render.auto_exposure");
  p.renderer.auto_exposure_max_stops = c.GetDouble("render.auto_exposure_max_stops");
  return p;
}

Camera ScenarioCamera(const RenderParams& p, const vehicle::RoverState& state) {
  Camera cam;
  cam.intrinsics = p.intrinsics;
  if (p.camera == "chase") {
    const Eigen::Isometry3d body = BodyToWorld(state);
    const Eigen::Vector3d forward(std::cos(state.yaw), std::sin(state.yaw), 0);
    // behind and above by the scale of a rover (a few metres long)
    const Eigen::Vector3d eye = body.translation() - 10.0 * forward + Eigen::Vector3d(0, 0, 5.0);
    cam.camera_to_world = LookAt(eye, body.translation() + 5.0 * forward);
  } else {
    cam.camera_to_world = MastCameraPose(state, p.mast);
  }
  return cam;
}

}  // namespace selene::render
