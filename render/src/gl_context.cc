#include "selene/render/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <mutex>
#include <vector>

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include "selene/runtime/check.h"

namespace selene::render {

namespace {

std::string EglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return fmt::format("EGL error 0x{:x}", e);
  }
}

// EGL set-up and tear-down, one thread at a time: EGL hands every context
// of the process the same display, and Mesa's eglInitialize rewrites that
// display's extension string while another thread may be reading it (two
// render threads opening their contexts at once, as `selene drive` does;
// ThreadSanitizer saw it).
std::mutex& EglSetupMutex() {
  static std::mutex m;
  return m;
}

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

}  // namespace

struct GlContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

// Initializes display and creates a GL 4.5 core context on it; returns an
// empty string on success, else why not.
std::string TryDisplay(EGLDisplay display, GlContext::Impl* out) {
  if (display == EGL_NO_DISPLAY) return "no display (" + EglErrorName(eglGetError()) + ")";
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return "eglInitialize failed (" + EglErrorName(eglGetError()) + ")";
  const char* ext = eglQueryString(display, EGL_EXTENSIONS);
  if (!HasExtension(ext, "EGL_KHR_surfaceless_context"))
    return fmt::format("EGL {}.{} without EGL_KHR_surfaceless_context", major, minor);
  if (!eglBindAPI(EGL_OPENGL_API)) return "eglBindAPI(EGL_OPENGL_API) failed (" + EglErrorName(eglGetError()) + ")";
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n = 0;
  // surfaceless contexts need no config; take one when offered
  if (!HasExtension(ext, "EGL_KHR_no_config_context") &&
      (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1)) {
    return "no EGL config with OpenGL";
  }
  const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(display, n > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctx_attribs);
  if (ctx == EGL_NO_CONTEXT) {
    return "no OpenGL 4.5 core context (" + EglErrorName(eglGetError()) + ")";
  }
  out->display = display;
  out->context = ctx;
  return {};
}

}  // namespace

GlContext::GlContext(const GlContextOptions& o) : impl_(std::make_unique<Impl>()) {
  std::lock_guard<std::mutex> lock(EglSetupMutex());
  std::vector<std::string> tried;
  const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (o.platform != GlPlatform::kSurfaceless) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    if (!HasExtension(client_ext, "EGL_EXT_device_enumeration") || query_devices == nullptr ||
        get_platform_display == nullptr) {
      tried.push_back("device: EGL_EXT_device_enumeration not offered");
    } else {
      EGLDeviceEXT devices[16];
      EGLint count = 0;
      query_devices(16, devices, &count);
      if (count == 0) tried.push_back("device: no EGL devices");
      for (EGLint k = 0; k < count && impl_->context == EGL_NO_CONTEXT; ++k) {
        if (o.device_index >= 0 && k != o.device_index) continue;
        std::string why = TryDisplay(get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[k], nullptr), impl_.get());
        if (why.empty()) {
          platform_ = fmt::format("device {}", k);
        } else {
          tried.push_back(fmt::format("device {}: {}", k, why));
        }
      }
      if (o.device_index >= count) tried.push_back(fmt::format("device: no device {} ({} found)", o.device_index, count));
    }
  }
  if (impl_->context == EGL_NO_CONTEXT && o.platform != GlPlatform::kDevice) {
    if (!HasExtension(client_ext, "EGL_MESA_platform_surfaceless") || get_platform_display == nullptr) {
      tried.push_back("surfaceless: EGL_MESA_platform_surfaceless not offered");
    } else {
      std::string why = TryDisplay(get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr),
                                   impl_.get());
      if (why.empty()) {
        platform_ = "surfaceless";
      } else {
        tried.push_back("surfaceless: " + why);
      }
    }
  }
  if (impl_->context == EGL_NO_CONTEXT) {
    std::string all;
    for (const auto& t : tried) all += (all.empty() ? "" : "; ") + t;
    throw Error("no EGL display for headless OpenGL 4.5 rendering (" + all +
                "); install libegl-mesa0 and libgl1-mesa-dri, or run where a GPU's EGL driver is present");
  }
  MakeCurrent();
  renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

GlContext::~GlContext() {
  std::lock_guard<std::mutex> lock(EglSetupMutex());
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(impl_->display, impl_->context);
    // the display stays initialized: EGL hands the same display to every
    // context of the process, and terminating it would end theirs too
  }
}

void GlContext::MakeCurrent() {
  SELENE_THROW_UNLESS(eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context),
                      "eglMakeCurrent failed: {}", EglErrorName(eglGetError()));
}

void GlContext::Release() { eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

}  // namespace selene::render
