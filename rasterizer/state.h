// The fixed-function state of a draw, named after the GL calls that set it. One
// DrawState value is everything a draw needs besides its program and buffers, so a pass
// is reproducible from what it was given.
#pragma once

#include <array>
#include <cstdint>

namespace xh {

class Texture;

inline constexpr int kMaxDrawBuffers = 8;  // GL_MAX_DRAW_BUFFERS (GL 4.5 minimum)
inline constexpr float kMaxLineWidth = 255.0f;  // ALIASED_LINE_WIDTH_RANGE upper end
inline constexpr float kMaxPointSize = 255.0f;  // POINT_SIZE_RANGE upper end

// Primitive modes (GL 4.5 §10.1). The adjacency modes (§10.1.11-14) carry each
// primitive's neighbouring vertices for a geometry stage; without one they draw as their
// base mode and the adjacent vertices are ignored.
enum class Topology : uint8_t {
  points,
  lines,
  line_strip,
  line_loop,
  triangles,
  triangle_strip,
  triangle_fan,
  lines_adjacency,
  line_strip_adjacency,
  triangles_adjacency,
  triangle_strip_adjacency,
};
inline constexpr Topology kLastTopology = Topology::triangle_strip_adjacency;

// What a mode's primitives are once assembled.
enum class PrimitiveClass : uint8_t { points, lines, triangles };

enum class IndexType : uint8_t { u8, u16, u32 };

// glPrimitiveRestartIndex / GL_PRIMITIVE_RESTART_FIXED_INDEX (GL 4.5 §10.3.6).
enum class PrimitiveRestart : uint8_t {
  off,
  fixed_index,  // the largest value of the index type restarts
  user_index,   // DrawState::restart_index restarts
};

enum class CompareFunc : uint8_t { never, less, equal, lequal, greater, notequal, gequal, always };
enum class CullFace : uint8_t { none, front, back, front_and_back };
enum class FrontFace : uint8_t { ccw, cw };

enum class BlendFactor : uint8_t {
  zero,
  one,
  src_color,
  one_minus_src_color,
  dst_color,
  one_minus_dst_color,
  src_alpha,
  one_minus_src_alpha,
  dst_alpha,
  one_minus_dst_alpha,
  constant_color,
  one_minus_constant_color,
};
enum class BlendEquation : uint8_t { add, subtract, reverse_subtract, min, max };

// glBlendFuncSeparatei / glBlendEquationSeparatei for one draw buffer.
struct BlendState {
  bool enable = false;
  BlendFactor src_rgb = BlendFactor::one, dst_rgb = BlendFactor::zero;
  BlendFactor src_alpha = BlendFactor::one, dst_alpha = BlendFactor::zero;
  BlendEquation eq_rgb = BlendEquation::add, eq_alpha = BlendEquation::add;

  static BlendState alpha() {  // src-alpha / one-minus-src-alpha ("over")
    return {true, BlendFactor::src_alpha, BlendFactor::one_minus_src_alpha,
            BlendFactor::one, BlendFactor::one_minus_src_alpha};
  }
  static BlendState additive() {
    return {true, BlendFactor::one, BlendFactor::one, BlendFactor::one, BlendFactor::one};
  }
};

// glColorMaski: which channels of a draw buffer are written.
struct ColorMask {
  bool r = true, g = true, b = true, a = true;
};

struct Viewport {  // glViewport: lower-left corner and size, in pixels
  int x = 0, y = 0, width = 0, height = 0;
};

struct Scissor {  // glScissor; disabled unless enable
  bool enable = false;
  int x = 0, y = 0, width = 0, height = 0;
};

struct DrawState {
  Viewport viewport;  // a zero size is refused; use the framebuffer's size
  float depth_near = 0.0f, depth_far = 1.0f;  // glDepthRange
  Scissor scissor;

  CullFace cull = CullFace::none;
  FrontFace front_face = FrontFace::ccw;

  bool depth_test = false;
  CompareFunc depth_func = CompareFunc::less;
  bool depth_write = true;

  // glPolygonOffset(factor, units); GL_POLYGON_OFFSET_FILL. Applies to filled
  // triangles only: in GL it does not apply to lines, so offset the filled pass instead.
  bool polygon_offset = false;
  float offset_factor = 0.0f, offset_units = 0.0f;

  // glLineWidth: widths above 1 are rounded to whole pixels (GL 4.5 §14.5.2.1, non-
  // antialiased wide lines); glPointSize: the side of a point's square, in pixels.
  float line_width = 1.0f;
  float point_size = 1.0f;

  std::array<BlendState, kMaxDrawBuffers> blend{};
  std::array<ColorMask, kMaxDrawBuffers> color_mask{};
  float blend_color[4] = {0.0f, 0.0f, 0.0f, 0.0f};  // glBlendColor

  // The textures the pass samples (its bound texture units). A texture both bound here
  // and attached to the framebuffer is a feedback loop, which GL leaves undefined
  // (GL 4.5 §9.3.1): such a draw is refused.
  std::array<const Texture*, 16> textures{};

  PrimitiveRestart restart = PrimitiveRestart::off;
  uint32_t restart_index = 0xFFFFFFFFu;
};

}  // namespace xh
