// A headless OpenGL context through EGL: no X, no window, no surface.
//
// Platforms, tried in this order for kAuto:
//   kDevice       EGL_EXT_device_enumeration + EGL_PLATFORM_DEVICE_EXT: a GPU
//                 where the driver exposes one (NVIDIA's EGL), else Mesa's
//                 software device;
//   kSurfaceless  EGL_MESA_platform_surfaceless: Mesa on the CPU (llvmpipe).
// The context is desktop OpenGL 4.5 core (what Mesa's llvmpipe offers; 4.6
// requests fail there). Rendering goes to framebuffer objects only.
//
// A context belongs to the thread that made it current; the renderer makes
// it current on its own thread (render_thread.h). EGL types stay in the .cc.
#pragma once

#include <memory>
#include <string>

namespace selene::render {

enum class GlPlatform { kAuto, kDevice, kSurfaceless };

struct GlContextOptions {
  GlPlatform platform = GlPlatform::kAuto;
  int device_index = -1;  // kDevice: which EGL device; < 0 the first that gives a context
};

class GlContext {
 public:
  // Throws selene::Error when no EGL display or no GL 4.5 core context can be
  // had, naming each platform tried and why it failed.
  explicit GlContext(const GlContextOptions& options = {});
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Binds the context to the calling thread (no surface). Throws on failure.
  void MakeCurrent();
  // Unbinds it from the calling thread.
  void Release();

  const std::string& platform() const { return platform_; }  // "device" or "surfaceless"
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  const std::string& version() const { return version_; }    // GL_VERSION

  struct Impl;  // opaque (EGL objects)

 private:
  std::unique_ptr<Impl> impl_;
  std::string platform_, renderer_, version_;
};

}  // namespace selene::render
