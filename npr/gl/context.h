// A headless OpenGL 4.5 core context through EGL: no window, no surface (EGL_KHR_surfaceless
// _context, EGL_KHR_no_config_context); render targets are FBOs. Found through
// EGL_EXT_platform_device (a GPU, or Mesa's software device: llvmpipe), else Mesa's
// surfaceless platform.
#pragma once

#include <string>

namespace xh {

struct GlContextOptions {
  // Only a software device (Mesa's llvmpipe): what the tests' tolerances are for.
  bool software_only = false;
  // llvmpipe's rasterizer threads (LP_NUM_THREADS, read when the device is opened); 0:
  // leave it as the environment says.
  int threads = 0;
};

class GlContext {
 public:
  // Throws xh::Error with one line saying why no context could be made.
  explicit GlContext(const GlContextOptions& options = {});
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void make_current();
  // "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6"
  const std::string& description() const { return description_; }
  bool software() const { return software_; }

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string description_;
  bool software_ = false;
};

}  // namespace xh
