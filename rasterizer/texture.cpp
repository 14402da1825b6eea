// Texture storage, clears and readback (see texture.h).
#include "rasterizer/texture.h"

#include "rasterizer/sampler.h"

#include <algorithm>
#include <cstring>

#include "rasterizer/error.h"

namespace xh {

const char* format_name(Format f) {
  switch (f) {
    case Format::rgba8: return "rgba8";
    case Format::rgba32f: return "rgba32f";
    case Format::r32f: return "r32f";
    case Format::r32ui: return "r32ui";
    case Format::depth32f: return "depth32f";
    case Format::srgb8_alpha8: return "srgb8_alpha8";
  }
  return "unknown";
}

size_t format_bytes(Format f) { return f == Format::rgba32f ? 16 : 4; }

Texture::Texture(Format format, int width, int height) : format_(format) {
  if (width <= 0 || height <= 0 || width > kMaxTextureSize || height > kMaxTextureSize) {
    throw Error("texture: size " + std::to_string(width) + "x" + std::to_string(height) +
                " is outside 1.." + std::to_string(kMaxTextureSize));
  }
  if (static_cast<unsigned>(format) > static_cast<unsigned>(Format::srgb8_alpha8)) {
    throw Error("texture: unsupported format " + std::to_string(static_cast<int>(format)));
  }
  width_ = width;
  height_ = height;
  pitch_ = (width + 3) & ~3;
  rows_ = (height + 3) & ~3;
  data_.assign(static_cast<size_t>(pitch_) * rows_ * format_bytes(format), std::byte{0});
}

namespace {
// The texel range of storage rows [b, e); e < 0 means to the end.
inline void row_range(int pitch, int rows, int b, int& e, size_t& first, size_t& n) {
  if (e < 0 || e > rows) e = rows;
  if (b < 0) b = 0;
  first = static_cast<size_t>(pitch) * b;
  n = b < e ? static_cast<size_t>(pitch) * (e - b) : 0;
}
}  // namespace

void Texture::clear(const glm::vec4& c, int row_begin, int row_end) {
  size_t first, n;
  row_range(pitch_, rows_, row_begin, row_end, first, n);
  switch (format_) {
    case Format::rgba8: {
      const uint32_t v = float_to_unorm8(c.r) | float_to_unorm8(c.g) << 8 |
                         float_to_unorm8(c.b) << 16 | float_to_unorm8(c.a) << 24;
      std::fill_n(texels<uint32_t>() + first, n, v);
      break;
    }
    case Format::srgb8_alpha8: {
      // A clear of an sRGB target encodes the colour like any write (GL 4.5 §17.3.9).
      const uint32_t v = float_to_unorm8(linear_to_srgb(c.r)) | float_to_unorm8(linear_to_srgb(c.g)) << 8 |
                         float_to_unorm8(linear_to_srgb(c.b)) << 16 | float_to_unorm8(c.a) << 24;
      std::fill_n(texels<uint32_t>() + first, n, v);
      break;
    }
    case Format::rgba32f: std::fill_n(texels<glm::vec4>() + first, n, c); break;
    case Format::r32f: std::fill_n(texels<float>() + first, n, c.r); break;
    default: throw Error(std::string("texture: clear(color) on a ") + format_name(format_) + " texture");
  }
}

void Texture::clear_uint(uint32_t value, int row_begin, int row_end) {
  if (format_ != Format::r32ui) {
    throw Error(std::string("texture: clear_uint on a ") + format_name(format_) + " texture");
  }
  size_t first, n;
  row_range(pitch_, rows_, row_begin, row_end, first, n);
  std::fill_n(texels<uint32_t>() + first, n, value);
}

void Texture::clear_depth(float depth, int row_begin, int row_end) {
  if (format_ != Format::depth32f) {
    throw Error(std::string("texture: clear_depth on a ") + format_name(format_) + " texture");
  }
  const float d = depth > 0.0f ? (depth < 1.0f ? depth : 1.0f) : 0.0f;
  size_t first, n;
  row_range(pitch_, rows_, row_begin, row_end, first, n);
  std::fill_n(texels<float>() + first, n, d);
}

glm::vec4 Texture::read(int x, int y) const {
  const size_t i = static_cast<size_t>(y) * pitch_ + x;
  switch (format_) {
    case Format::rgba8:
    case Format::srgb8_alpha8: {
      const uint32_t v = texels<uint32_t>()[i];
      return glm::vec4(v & 255u, v >> 8 & 255u, v >> 16 & 255u, v >> 24) / 255.0f;
    }
    case Format::rgba32f: return texels<glm::vec4>()[i];
    case Format::r32f: return glm::vec4(texels<float>()[i], 0.0f, 0.0f, 1.0f);
    case Format::r32ui: return glm::vec4(static_cast<float>(texels<uint32_t>()[i]), 0.0f, 0.0f, 1.0f);
    case Format::depth32f: return glm::vec4(texels<float>()[i], 0.0f, 0.0f, 1.0f);
  }
  return glm::vec4(0.0f);
}

uint32_t Texture::read_uint(int x, int y) const {
  return texels<uint32_t>()[static_cast<size_t>(y) * pitch_ + x];
}

float Texture::read_depth(int x, int y) const {
  return texels<float>()[static_cast<size_t>(y) * pitch_ + x];
}

std::vector<std::byte> Texture::bytes() const {
  const size_t row = static_cast<size_t>(width_) * format_bytes(format_);
  const size_t pitch_bytes = static_cast<size_t>(pitch_) * format_bytes(format_);
  std::vector<std::byte> out(row * height_);
  for (int y = 0; y < height_; ++y) {
    std::memcpy(out.data() + row * y, data_.data() + pitch_bytes * y, row);
  }
  return out;
}

}  // namespace xh
