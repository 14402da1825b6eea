// Textures: 2D images in GL's internal formats. A render pass writes them as colour and
// depth attachments; a later pass (the post stage) reads them.
//
// Storage is row-major with row 0 at the bottom, as GL's window coordinates and
// glReadPixels have it (GL 4.5 §8.5, §18.2); image files are written top row first by
// io/. Width and height are padded up to multiples of 4 in memory so that a 4x4
// rasterization block never reads or writes outside the allocation; the padding is never
// visible through this interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace xh {

enum class Format : uint8_t {
  rgba8,      // GL_RGBA8, unsigned normalized, 4 bytes
  rgba32f,    // GL_RGBA32F, 16 bytes
  r32f,       // GL_R32F, 4 bytes
  r32ui,      // GL_R32UI, 4 bytes (primitive ids)
  depth32f,   // GL_DEPTH_COMPONENT32F, 4 bytes
  srgb8_alpha8,  // GL_SRGB8_ALPHA8: rgba8 storage holding sRGB-encoded colour, linear alpha;
                 // encoded when written (clears, output merge), decoded when sampled
};

const char* format_name(Format f);
size_t format_bytes(Format f);
inline bool is_depth(Format f) { return f == Format::depth32f; }
inline bool is_integer(Format f) { return f == Format::r32ui; }

// The largest texture side this implementation accepts (GL_MAX_TEXTURE_SIZE and
// GL_MAX_VIEWPORT_DIMS). It also bounds window coordinates for the fixed-point rasterizer.
inline constexpr int kMaxTextureSize = 16384;

// Storage aligned to cache lines. Two workers write horizontally adjacent tiles at the
// same time; with malloc's 16-byte alignment every 64-pixel tile row began and ended
// inside a cache line shared with the neighbouring tile, and the lines ping-ponged between
// the cores: 2 threads spent 1.55x the CPU time of 1 on the same raster work (perf).
template <class T> struct CacheAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheAligned() = default;
  template <class U> CacheAligned(const CacheAligned<U>&) {}  // NOLINT: allocator rebind
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
  template <class U> bool operator==(const CacheAligned<U>&) const { return true; }
};

class Texture {
 public:
  Texture() = default;
  // Throws xh::Error for a zero or negative size, a side over kMaxTextureSize.
  Texture(Format format, int width, int height);
  Texture(const Texture&) = default;
  Texture& operator=(const Texture&) = default;
  // A moved-from texture is empty (0 x 0), not a size without storage.
  Texture(Texture&& o) noexcept { *this = std::move(o); }
  Texture& operator=(Texture&& o) noexcept {
    if (this == &o) return *this;
    format_ = o.format_;
    width_ = std::exchange(o.width_, 0);
    height_ = std::exchange(o.height_, 0);
    pitch_ = std::exchange(o.pitch_, 0);
    rows_ = std::exchange(o.rows_, 0);
    data_ = std::move(o.data_);
    o.data_.clear();
    return *this;
  }

  Format format() const { return format_; }
  int width() const { return width_; }
  int height() const { return height_; }
  // Row pitch of the storage, in texels (width rounded up to a multiple of 4).
  int pitch() const { return pitch_; }
  bool empty() const { return width_ == 0; }

  // Raw texel storage: texel (x, y) starts at data() + (y * pitch() + x) * format_bytes.
  std::byte* data() { return data_.data(); }
  const std::byte* data() const { return data_.data(); }
  template <class U> U* texels() { return reinterpret_cast<U*>(data_.data()); }
  template <class U> const U* texels() const { return reinterpret_cast<const U*>(data_.data()); }

  // Clears, as glClearBuffer*: the whole image (no scissor), or the storage rows
  // [row_begin, row_end) of it (Renderer::clear runs bands of rows in parallel).
  void clear(const glm::vec4& color, int row_begin = 0, int row_end = -1);  // rgba8, srgb8_alpha8, rgba32f, r32f
  void clear_uint(uint32_t value, int row_begin = 0, int row_end = -1);     // r32ui
  void clear_depth(float depth, int row_begin = 0, int row_end = -1);       // depth32f, clamped to [0, 1]
  int storage_rows() const { return rows_; }

  // Texel reads for tests and readback, as floats (rgba8 and srgb8_alpha8 normalized, the
  // stored values as glReadPixels returns them) or integers.
  glm::vec4 read(int x, int y) const;
  uint32_t read_uint(int x, int y) const;
  float read_depth(int x, int y) const;

  // The visible texels in row order, bottom row first (no padding): what a test hashes.
  std::vector<std::byte> bytes() const;

 private:
  Format format_ = Format::rgba8;
  int width_ = 0, height_ = 0, pitch_ = 0, rows_ = 0;
  std::vector<std::byte, CacheAligned<std::byte>> data_;
};

// GL's float -> normalized unsigned 8-bit conversion (GL 4.5 §2.3.5.2): clamp to [0, 1],
// multiply by 255, round to nearest; NaN becomes 0. Used by clears and the output merge.
inline uint32_t float_to_unorm8(float c) {
  const float k = c > 0.0f ? (c < 1.0f ? c : 1.0f) : 0.0f;
  return static_cast<uint32_t>(k * 255.0f + 0.5f);
}

}  // namespace xh
