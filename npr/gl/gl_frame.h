// The GL path: the frame of npr/frame.h (the same passes, state, meshes, adjacency,
// camera and parameters) drawn by OpenGL 4.5 with the GLSL twins of the filters
// (npr/glsl/), read back into the CPU pipeline's image type. The CPU pipeline is the
// oracle for GL and GL is the check on the CPU pipeline (crosshatch compare).
//
// Each filter's uniforms are declared from its parameter list (params.h), prepended to
// its GLSL, so a parameter cannot exist on one side only; the few a GL application sets
// by other means are listed in gl_host_params().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "npr/frame.h"
#include "npr/gl/context.h"

namespace xh {

// A parameter the GL path delivers other than as a uniform of the same name, and how.
struct GlHostParam {
  const char* name;  // "outlines.line_width"
  const char* how;
};
const std::vector<GlHostParam>& gl_host_params();

// The uniform declarations of one filter's parameters, as prepended to its GLSL:
// "uniform int num_divisions;\n..." (host parameters left out).
std::string glsl_param_uniforms(const std::string& filter, const std::vector<ParamRef>& params);

// Where one parameter reached the GL program: found as an active uniform, and the value
// GL holds after the frame set it (glGetUniform), as text in set_param's form.
struct GlParamCheck {
  std::string filter, name;
  bool host = false;     // delivered by other means (gl_host_params)
  bool active = false;   // an active uniform of the filter's program
  std::string gl_value;  // the value GL holds
};

class GlRenderer {
 public:
  // Throws xh::Error (one line) where no context can be made.
  explicit GlRenderer(const GlContextOptions& options = {});
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  const GlContext& context() const;

  // The frame, as render_frame (frame.h) renders it, read back into host memory. With a
  // cache the image is read into a kept one of that size (give it back with
  // cache->recycle), as a GL application reads back into the buffer it keeps: a new 1080p
  // image each frame is 8 MB zeroed and, on a 2-core VM, as often as not its pages
  // faulted in afresh (glibc returns such blocks to the system when freed), which bench
  // would have counted as llvmpipe's time.
  Texture render_frame(const FrameScene& scene, FilterChain& chain, int w, int h, FrameStats* stats = nullptr,
                       FrameCache* cache = nullptr);

  // Every parameter of every filter the chain uses, as the last render_frame left it in
  // GL's programs.
  std::vector<GlParamCheck> check_params(const FilterChain& chain);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace xh
