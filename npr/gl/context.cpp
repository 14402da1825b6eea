// The EGL context (context.h).
#include "npr/gl/context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "rasterizer/error.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace xh {

void steady_heap_for_benchmark() {
#ifdef __GLIBC__
  // Setting either also turns off glibc's dynamic adjustment of both (mallopt(3)). 32 MB is
  // the largest mmap threshold glibc accepts on 64-bit.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

namespace {

std::string egl_error(const char* what) {
  char b[96];
  std::snprintf(b, sizeof(b), "%s failed (EGL error 0x%04x)", what, unsigned(eglGetError()));
  return b;
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// An OpenGL 4.5 core context on an initialized display, or nullptr.
EGLContext create_context(EGLDisplay d) {
  if (!has_extension(eglQueryString(d, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) return EGL_NO_CONTEXT;
  if (!eglBindAPI(EGL_OPENGL_API)) return EGL_NO_CONTEXT;
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  return eglCreateContext(d, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
}

}  // namespace

GlContext::GlContext(const GlContextOptions& options) {
  if (options.threads > 0) setenv("LP_NUM_THREADS", std::to_string(options.threads).c_str(), 1);
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_display) throw Error("GL: EGL has no eglGetPlatformDisplayEXT (install libegl1 and libegl-mesa0)");
  std::string tried;
  auto try_display = [&](EGLDisplay d, bool software, const char* what) {
    if (d == EGL_NO_DISPLAY) return false;
    EGLint major = 0, minor = 0;
    if (!eglInitialize(d, &major, &minor)) {
      tried += std::string(tried.empty() ? "" : "; ") + what + ": " + egl_error("eglInitialize");
      return false;
    }
    EGLContext c = create_context(d);
    if (c == EGL_NO_CONTEXT) {
      tried += std::string(tried.empty() ? "" : "; ") + what + ": no OpenGL 4.5 core surfaceless context";
      eglTerminate(d);
      return false;
    }
    display_ = d;
    context_ = c;
    software_ = software;
    return true;
  };

  // 1. EGL devices: a GPU first (unless software_only), then Mesa's software device.
  if (has_extension(client, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint n = 0;
    if (query_devices && query_string && query_devices(0, nullptr, &n) && n > 0) {
      std::vector<EGLDeviceEXT> devices(size_t(n), nullptr);
      query_devices(n, devices.data(), &n);
      for (int pass = options.software_only ? 1 : 0; pass < 2 && !context_; ++pass) {
        for (EGLint i = 0; i < n && !context_; ++i) {
          const bool software = has_extension(query_string(devices[size_t(i)], EGL_EXTENSIONS), "EGL_MESA_device_software");
          if (software != (pass == 1)) continue;
          try_display(get_display(EGL_PLATFORM_DEVICE_EXT, devices[size_t(i)], nullptr), software,
                      software ? "software device" : "device");
        }
      }
    }
  }
  // 2. Mesa's surfaceless platform (software where there is no render node).
  if (!context_ && has_extension(client, "EGL_MESA_platform_surfaceless")) {
    try_display(get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), true, "surfaceless platform");
  }
  if (!context_) {
    throw Error("GL: no OpenGL 4.5 core context without a window" + (tried.empty() ? std::string(" (no EGL device or surfaceless platform)") : ": " + tried));
  }
  make_current();
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  description_ = std::string(renderer ? renderer : "?") + ", " + (version ? version : "?");
  if (renderer && std::strstr(renderer, "llvmpipe")) software_ = true;
  if (options.software_only && !software_) {
    throw Error("GL: asked for a software device, got " + description_);
  }
}

GlContext::~GlContext() {
  if (context_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

void GlContext::make_current() {
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) throw Error("GL: " + egl_error("eglMakeCurrent"));
}

}  // namespace xh
