// The headless renderer: terrain (chunked LOD), rocks, a habitat, the rover
// drawn articulated from its state, lit by the Sun and earthshine with lunar
// reflectance models, Sun shadows and headlights, seen by pinhole cameras;
// and the LSOS render-based line of sight (seed 000 section IV.A).
//
// Outputs of a frame: 8-bit sRGB (exposure, then the sRGB curve), and on
// request the linear radiance (W/m^2/sr, for quantitative use), the Sun's
// visibility (0 in shadow, 1 lit) and the world position of each pixel.
// Images are row-major with row 0 at the top. The scene is monochrome
// (regolith grey), so radiance is one channel.
//
// Shadows: two Sun shadow maps, one of the static scene (terrain, rocks,
// habitat) refreshed only when the Sun has moved more than
// shadow_refresh_deg or the view has left the region the map covers, and
// one of the rover, small and redrawn every frame. Optional soft shadows
// follow the Sun's disc (percentage-closer soft shadows, penumbra width =
// receiver-to-blocker distance x tan of the Sun's angular radius).
//
// Threading: every call needs the GlContext current on the calling thread
// (render_thread.h owns that in real time). Not thread-safe.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "selene/render/camera.h"
#include "selene/render/photometry.h"
#include "selene/render/terrain_mesh.h"
#include "selene/terrain/height_grid.h"
#include "selene/terrain/synthetic.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::render {

class GlContext;

struct RendererOptions {
  Photometry photometry;
  TerrainMeshOptions terrain;
  bool shadows = true;
  bool soft_shadows = false;
  int shadow_map_size = 4096;        // static map, texels a side
  double shadow_range_m = 150;       // half-size of the square the static map covers
  double shadow_refresh_deg = 0.05;  // Sun motion that forces a static-map refresh
  int rover_shadow_map_size = 1024;  // dynamic map around the rover, 12 m a side
  double lod_tolerance_px = 2.0;     // screen-space geometric error allowed (shading keeps full detail)
  int64_t triangle_budget = 150000;  // terrain triangles per view
  double rock_range_m = 80;          // rocks drawn within this distance of the camera
  double white_radiance = 0;         // W/m^2/sr shown as white; 0: twice a sunlit Lambert surface's
  bool terrain_bounce = true;        // light reflected from the surrounding terrain
  bool depth_prepass = false;        // lay depth first, then shade each pixel once (slower on llvmpipe)
  double ambient_radiance = 0;       // W/m^2/sr added everywhere (0: physical, black shadows)
  // Auto-exposure, as a rover's navigation camera meters (AutoExposure
  // below): off, every frame has the fixed exposure of white_radiance.
  bool auto_exposure = false;
  double auto_exposure_max_stops = 10;  // at most this much brighter than the fixed exposure

  void Validate() const;  // throws selene::Error naming the bad value
};

// A spotlight on the rover (body frame), inverse-square falloff.
struct Headlight {
  Eigen::Vector3d position_body{1.0, 0.0, 0.6};
  Eigen::Vector3d direction_body{1.0, 0.0, -0.25};
  double intensity_W_sr = 300;     // on the axis
  double half_angle_rad = 0.5;     // cone, with a smooth edge over the outer 20 %
};

// An extra box in the scene (test scenes, structures).
struct SceneBox {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // centre and axes
  Eigen::Vector3d size{1, 1, 1};
};

struct FrameRequest {
  bool rgb = true;
  bool radiance = false;     // linear radiance and Sun visibility
  bool positions = false;    // world position per pixel (NaN for the sky)
  bool depth = false;        // depth per pixel along the optical axis (m; +inf for the sky), for time_warp.h
  // With auto-exposure: meter this very frame and render it again until its
  // exposure holds (a still, e.g. selene render); otherwise a frame meters
  // for the next one (video: no flicker, at most a step a frame).
  bool settle_exposure = false;
};

// Auto-exposure (RendererOptions::auto_exposure). A frame is metered on its
// linear radiance: the median of the pixels that receive any light (the
// black sky and unlit shadow are left out, as a navigation camera's
// metering window ignores them) is brought to kAutoExposureKey of white,
// only ever brighter than the fixed exposure (a sunlit scene keeps it) and
// by at most max_stops. Returned as the gain over the fixed exposure;
// nullopt when under 1 % of the pixels receive light (nothing to meter).
inline constexpr double kAutoExposureKey = 0.18;   // mid grey (linear), as photographic metering
inline constexpr double kAutoExposureStepStops = 0.5;     // per frame, in video
inline constexpr double kAutoExposureDeadbandStops = 1.0 / 6;  // changes smaller than this are not made
std::optional<double> MeteredExposureGain(const std::vector<float>& radiance, double fixed_white, double max_stops);
// The next frame's gain: toward target by at most a step, none inside the deadband.
double StepExposureGain(double gain, double target);

struct FrameStats {
  int64_t terrain_triangles = 0;
  int chunks_drawn = 0, chunks_culled = 0;
  double lod_tolerance_px = 0;
  int rocks_drawn = 0;
  bool static_shadow_refreshed = false;
  int64_t static_shadow_refreshes = 0;  // so far
  double gpu_ms = 0;  // submission to finish, readback excluded
  double exposure_gain = 1;  // over the fixed exposure (auto-exposure; 1 without)
  int exposure_passes = 1;   // renders of this frame (settle_exposure)
};

struct Frame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;       // 3 bytes a pixel (grey in all three)
  std::vector<float> radiance;    // W/m^2/sr
  std::vector<float> sun_visibility;
  std::vector<float> position;    // x y z a pixel, world
  std::vector<float> depth;       // m along the camera's z (+inf: sky, the Earth included)
  FrameStats stats;
};

// The centre-pixel colour of the LSOS line-of-sight render and its verdict.
struct RenderedSight {
  bool visible = false;
  uint8_t centre_rgb[3] = {0, 0, 0};
};

class Renderer {
 public:
  // Needs ctx current on this thread. Throws selene::Error on bad options or
  // when a shader fails to compile (the driver's log in the message).
  Renderer(GlContext* ctx, const RendererOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The terrain: a height grid (level 0 of the terrain cache around the
  // site, or a synthetic one) and the rocks on it. The rocks too small for
  // the grid (diameter under three post spacings) are drawn as domes.
  void SetTerrain(const terrain::HeightGrid& grid, const std::vector<terrain::Rock>& rocks = {});
  static constexpr double kHabitatRadiusM = 2.5, kHabitatHeightM = 3.5;
  void SetHabitat(const Eigen::Vector3d& ground_point, double radius_m = kHabitatRadiusM,
                  double height_m = kHabitatHeightM);
  void SetBoxes(std::vector<SceneBox> boxes);
  // The rover as drawn: its vehicle file's body, wheels and layout, and the
  // mast (the head sits just behind the mount's optical centre).
  void SetRover(const vehicle::VehicleDescription& vehicle, const MastMount& mast = {});
  void SetRoverState(const vehicle::RoverState& state);
  void SetHeadlights(std::vector<Headlight> lights);
  void SetIllumination(const Illumination& light);

  // The LSOS debug line from a to b on the 8-bit image (green: visible,
  // red: blocked), hidden where the scene is in front of it; nullopt removes it.
  struct SightOverlay {
    Eigen::Vector3d a, b;
    bool visible = true;
  };
  void SetSightOverlay(std::optional<SightOverlay> line);
  // Polylines on the 8-bit image (the predictive view's predicted path,
  // footprint, ghost of the last known pose), hidden where the scene is in
  // front; rgb in [0, 1]. Replaces the previous set. width_m > 0 draws a
  // flat ribbon that wide (level across, following the points along), which
  // stays readable at any distance a path on the ground is seen from; 0: a
  // line one pixel wide.
  struct OverlayLine {
    std::vector<Eigen::Vector3d> points;
    Eigen::Vector3f rgb{1, 1, 0};
    double width_m = 0;
  };
  void SetOverlayLines(std::vector<OverlayLine> lines);

  // Throws selene::Error when no terrain was set or the camera is invalid.
  Frame Render(const Camera& camera, const FrameRequest& request = {});
  double exposure_gain() const;  // what the next frame gets

  // LSOS line of sight from a to b: a 32 x 32 render from a towards b with
  // an octahedral ornament of radius ornament_m in the sensor colour at b;
  // visible when the centre pixel shows that colour. Terrain, rocks, the
  // habitat and (unless exclude_rover) the rover occlude.
  RenderedSight SightLine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ornament_m = 0.25,
                          bool exclude_rover = true);
  // The sight-line image of the last SightLine call (32 x 32 rgb), for debugging.
  const std::vector<uint8_t>& last_sight_image() const;

  const ChunkedTerrain* terrain() const;
  const RendererOptions& options() const { return o_; }

  struct Impl;  // opaque (GL objects)

 private:
  Frame RenderOnce(const Camera& camera, const FrameRequest& request, bool meter);
  std::unique_ptr<Impl> impl_;
  RendererOptions o_;
};

// Image files and JPEG bytes of a frame: image_file.h.

}  // namespace selene::render
