// Time warp: the newest full render reprojected by its depth to a newer
// camera pose, so the predicted view can be shown at the display's rate
// while full renders come at a lower one (the "asynchronous time warp" of
// head-mounted displays; depth-image-based rendering as in McMillan and
// Bishop 1995, "Plenoptic modeling", SIGGRAPH, and Mark, McMillan and
// Bishop 1997, "Post-rendering 3D warping", I3D).
//
// On the CPU, in three passes over a frame (no GL: it runs beside the
// renderer, on its own thread):
//   1. forward: every source pixel, unprojected at its depth (the sky at
//      infinity: rotation only), lands in the target image; a depth buffer
//      keeps the nearest (the target's depth image, surfaces only);
//   2. backward: every covered target pixel, unprojected at that depth and
//      projected into the source, takes the source's colour there,
//      bilinearly interpolated (no resampling blocks as a pixel splat has);
//   3. holes (pixels no source pixel reached: disocclusions behind near
//      objects, stretched ground, the image border a turn brings in) are
//      filled from their farther covered neighbour in the row (else in the
//      column), ring by ring: the background, not the occluder, is what a
//      disocclusion hides.
// Both cameras have pinhole intrinsics (camera.h), not necessarily the
// same: a source rendered wider than the target (a guard band) leaves no
// border holes for turns within the band.
#pragma once

#include <cstdint>
#include <vector>

#include "selene/render/camera.h"
#include "selene/render/renderer.h"

namespace selene::render {

struct WarpStats {
  double covered_fraction = 0;  // target pixels a source pixel reached (pass 1)
  int64_t holes = 0;            // filled in pass 3
  int fill_rings = 0;           // pass 3's iterations
  double ms = 0;                // wall time of the warp
  double cpu_ms = 0;            // the calling thread's CPU time in it (a shared machine's fair figure)
};

class TimeWarp {
 public:
  // Warps src (its rgb and depth: FrameRequest::depth) seen by src_camera to
  // dst_camera: out gets dst's size and rgb (radiance and positions empty,
  // stats zero). Throws selene::Error when src lacks rgb or depth, or their
  // size is not src_camera's.
  void Warp(const Frame& src, const Camera& src_camera, const Camera& dst_camera, Frame* out,
            WarpStats* stats = nullptr);

 private:
  std::vector<float> zbuf_;     // target depth (m along its axis); < 0 none, +inf sky
  std::vector<int32_t> holes_, next_;
};

}  // namespace selene::render
