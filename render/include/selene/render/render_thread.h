// The renderer in real time: its own thread owns the GL context (created
// there), takes the newest published snapshot at the camera rate (wall
// clock) and hands each frame to a sink. It runs 10 nice levels below the
// thread that made it (and so do the software rasterizer's worker threads it
// starts), below the sim loop. The sim thread only publishes
// (a try-lock box: it never waits on the renderer); a slow renderer skips
// snapshots, it never delays the loop.
//
// In batch runs there is no thread: the sim thread calls Renderer::Render
// itself at the camera rate in simulation time (see `selene run`), so the
// images of a seeded run are reproducible.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "selene/render/gl_context.h"
#include "selene/render/renderer.h"
#include "selene/runtime/handoff.h"
#include "selene/vehicle/multibody_rover.h"

namespace selene::render {

struct RenderSnapshot {
  int64_t tick = -1;  // < 0: nothing published yet
  double sim_time_s = 0;
  vehicle::RoverState state;
  Illumination light;
  std::vector<Renderer::OverlayLine> overlays;  // drawn on this frame's 8-bit image
  std::vector<std::string> caption;  // text lines for the sink to print on the image (a HUD); not rendered here
  // When the producer took the snapshot, on its own wall clock (e.g. Unix
  // ns); carried to the sink with the frame, for latency measures. 0: not set.
  int64_t taken_wall_ns = 0;
};

struct RenderThreadStats {
  int64_t frames = 0;          // rendered
  int64_t repeats_skipped = 0; // camera periods with no newer snapshot
  int64_t late = 0;            // frames that took longer than the camera period
  double last_ms = 0, max_ms = 0, total_ms = 0;
};

class RenderThread {
 public:
  // setup runs once on the render thread with the new renderer (terrain,
  // rover, habitat); camera gives the view of a snapshot; sink receives
  // every frame, on the render thread. An error in setup, camera or sink
  // stops the thread; error() then says what it was.
  using Setup = std::function<void(Renderer*)>;
  using CameraOf = std::function<Camera(const RenderSnapshot&)>;
  using Sink = std::function<void(const RenderSnapshot&, const Frame&)>;
  // prepare (optional) runs before each frame, on the render thread (e.g. a
  // line-of-sight query and its overlay)
  using Prepare = std::function<void(const RenderSnapshot&, Renderer*)>;
  // request: what each frame reads back (e.g. its depth, for a time warp).
  RenderThread(const RendererOptions& options, double rate_hz, Setup setup, CameraOf camera, Sink sink,
               Prepare prepare = nullptr, const FrameRequest& request = {});
  ~RenderThread();  // stops and joins
  RenderThread(const RenderThread&) = delete;
  RenderThread& operator=(const RenderThread&) = delete;

  // Sim thread: never blocks (a busy box drops this snapshot; the next wins).
  void Publish(const RenderSnapshot& s) { box_.TrySet(s); }
  void Stop();
  bool running() const { return running_.load(); }
  // Empty while healthy.
  std::string error() const;
  RenderThreadStats stats() const;
  std::string renderer_name() const;

 private:
  void Run(RendererOptions options, double rate_hz, Setup setup, CameraOf camera, Sink sink, Prepare prepare,
           FrameRequest request);
  TryLockBox<RenderSnapshot> box_;
  std::atomic<bool> stop_{false}, running_{true};
  mutable std::mutex mutex_;  // error_, stats_, renderer_
  std::string error_, renderer_;
  RenderThreadStats stats_;
  std::thread thread_;
};

}  // namespace selene::render
