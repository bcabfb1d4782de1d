#include "selene/render/render_thread.h"

#include <algorithm>
#include <cerrno>
#include <chrono>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "selene/runtime/check.h"

namespace selene::render {

RenderThread::RenderThread(const RendererOptions& options, double rate_hz, Setup setup, CameraOf camera, Sink sink,
                           Prepare prepare, const FrameRequest& request) {
  SELENE_THROW_UNLESS(rate_hz > 0 && rate_hz <= 1000, "render rate {} Hz must lie in (0, 1000]", rate_hz);
  options.Validate();
  thread_ = std::thread(&RenderThread::Run, this, options, rate_hz, std::move(setup), std::move(camera), std::move(sink),
                        std::move(prepare), request);
}

RenderThread::~RenderThread() { Stop(); }

void RenderThread::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::string RenderThread::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

RenderThreadStats RenderThread::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::string RenderThread::renderer_name() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return renderer_;
}

void RenderThread::Run(RendererOptions options, double rate_hz, Setup setup, CameraOf camera, Sink sink,
                       Prepare prepare, FrameRequest request) {
  using Clock = std::chrono::steady_clock;
  // below the sim thread: this thread and the rasterizer's workers it
  // starts (they inherit its nice value) yield the cores to the loop, 10
  // nice levels below the thread that started it (a process started at
  // nice 10 keeps the order)
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int nice_base = getpriority(PRIO_PROCESS, tid);
  setpriority(PRIO_PROCESS, tid, std::min((errno == 0 ? nice_base : 0) + 10, 19));
  try {
    GlContext ctx;
    Renderer renderer(&ctx, options);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      renderer_ = ctx.renderer();
    }
    if (setup) setup(&renderer);
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
    auto next = Clock::now();
    uint64_t last_version = 0;
    while (!stop_.load()) {
      RenderSnapshot snap;
      uint64_t version = 0;
      snap = box_.Get(&version);
      if (snap.tick >= 0 && version != last_version) {
        last_version = version;
        renderer.SetRoverState(snap.state);
        renderer.SetIllumination(snap.light);
        renderer.SetOverlayLines(snap.overlays);
        const auto t0 = Clock::now();
        if (prepare) prepare(snap, &renderer);
        const Frame f = renderer.Render(camera(snap), request);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        sink(snap, f);
        std::lock_guard<std::mutex> lock(mutex_);
        ++stats_.frames;
        stats_.last_ms = ms;
        stats_.max_ms = std::max(stats_.max_ms, ms);
        stats_.total_ms += ms;
        if (ms > 1e3 / rate_hz) ++stats_.late;
      } else if (snap.tick >= 0) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++stats_.repeats_skipped;
      }
      next += period;
      const auto now = Clock::now();
      if (next < now) next = now;  // behind: start the next frame at once, never catch up in a burst
      std::this_thread::sleep_until(next);
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = e.what();
  }
  running_.store(false);
}

}  // namespace selene::render
