// Tonal art map generation (see tonal_art_map.h).
#include "npr/tonal_art_map.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "rasterizer/error.h"

namespace xh {
namespace {

// A stroke in texture space [0, 1)^2, wrapping (the texture repeats).
struct Stroke {
  float u, v;       // start
  float length;     // along its direction, in texture widths
  float slope;      // small tilt across its direction
  bool along_v;     // false: along u (hatching); true: along v (cross-hatching)
};

// A small fixed generator (SplitMix32-style), so the strokes are the same everywhere.
struct Rng {
  uint32_t s;
  uint32_t next() {
    s += 0x9E3779B9u;
    uint32_t z = s;
    z = (z ^ (z >> 16)) * 0x85EBCA6Bu;
    z = (z ^ (z >> 13)) * 0xC2B2AE35u;
    return z ^ (z >> 16);
  }
  float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }
};

std::vector<Stroke> stroke_sequence(bool along_v, size_t n, uint32_t seed) {
  Rng rng{seed};
  std::vector<Stroke> s(n);
  for (Stroke& k : s) {
    k.u = rng.uniform();
    k.v = rng.uniform();
    k.length = 0.3f + 0.4f * rng.uniform();
    k.slope = (rng.uniform() - 0.5f) * 0.12f;
    k.along_v = along_v;
  }
  return s;
}

// One level of one tone: ink coverage in [0, 1] per texel (1 = fully inked).
struct Canvas {
  int n;
  std::vector<uint8_t> ink;
  size_t inked = 0;
  explicit Canvas(int size) : n(size), ink(size_t(size) * size, 0) {}
  double coverage() const { return double(inked) / double(ink.size()); }
  // A one-texel-wide line, one texel per step along its direction.
  void draw(const Stroke& k) {
    const int steps = std::max(1, int(std::lround(k.length * float(n))));
    const float u0 = k.u * float(n), v0 = k.v * float(n);
    for (int t = 0; t < steps; ++t) {
      const float a = float(t), b = float(t) * k.slope;
      const float x = k.along_v ? u0 + b : u0 + a, y = k.along_v ? v0 + a : v0 + b;
      const int ix = ((int(std::floor(x)) % n) + n) % n, iy = ((int(std::floor(y)) % n) + n) % n;
      uint8_t& c = ink[size_t(iy) * size_t(n) + size_t(ix)];
      if (!c) {
        c = 1;
        ++inked;
      }
    }
  }
};

Texture pack(const std::array<const std::vector<float>*, 3>& tones, int n) {
  Texture t(Format::rgba8, n, n);
  uint32_t* p = t.texels<uint32_t>();
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      uint32_t c = 0xFF000000u;
      for (int ch = 0; ch < 3; ++ch) {
        const float v = (*tones[size_t(ch)])[size_t(y) * size_t(n) + size_t(x)];
        c |= uint32_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)) << (8 * ch);
      }
      p[size_t(y) * size_t(t.pitch()) + size_t(x)] = c;
    }
  return t;
}

}  // namespace

TonalArtMap make_tonal_art_map(int size) {
  if (size < kMinDrawnLevelSize || size > 4096 || (size & (size - 1)) != 0) {
    throw Error("tonal art map: size " + std::to_string(size) + " must be a power of two in [" +
                std::to_string(kMinDrawnLevelSize) + ", 4096]");
  }
  // Enough strokes for the darkest tone at level 0 many times over.
  const size_t budget = size_t(size) * 64;
  const std::vector<Stroke> hatch = stroke_sequence(false, budget, 0x1234u);
  const std::vector<Stroke> cross = stroke_sequence(true, budget, 0xBEEFu);

  int levels = 0;
  for (int s = size; s >= 1; s /= 2) ++levels;
  // paper[level][tone]: 1 - ink, per texel.
  std::vector<std::array<std::vector<float>, kHatchTones>> paper(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l) {
    const int n = size >> l;
    if (n < kMinDrawnLevelSize) {
      // Box filter of the level above: keeps each tone's mean exactly.
      for (int k = 0; k < kHatchTones; ++k) {
        const std::vector<float>& src = paper[size_t(l - 1)][size_t(k)];
        std::vector<float>& dst = paper[size_t(l)][size_t(k)];
        dst.assign(size_t(n) * n, 0.0f);
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x) {
            const size_t m = size_t(2 * n);
            dst[size_t(y) * n + x] = 0.25f * (src[size_t(2 * y) * m + 2 * x] + src[size_t(2 * y) * m + 2 * x + 1] +
                                              src[size_t(2 * y + 1) * m + 2 * x] + src[size_t(2 * y + 1) * m + 2 * x + 1]);
          }
      }
      continue;
    }
    Canvas c(n);
    size_t nh = 0, nc = 0;
    for (int k = 0; k < kHatchTones; ++k) {
      // Tones 0-2 hatch along u only; darker tones alternate cross strokes and hatching.
      while (c.coverage() < double(kToneCoverage[size_t(k)])) {
        const bool use_cross = k >= 3 && nc <= nh / 2;
        if (use_cross ? nc >= budget : nh >= budget) break;
        c.draw(use_cross ? cross[nc++] : hatch[nh++]);
      }
      std::vector<float>& dst = paper[size_t(l)][size_t(k)];
      dst.resize(c.ink.size());
      for (size_t i = 0; i < dst.size(); ++i) dst[i] = c.ink[i] ? 0.0f : 1.0f;
    }
  }
  std::vector<Texture> light, dark;
  for (int l = 0; l < levels; ++l) {
    const auto& t = paper[size_t(l)];
    light.push_back(pack({&t[0], &t[1], &t[2]}, size >> l));
    dark.push_back(pack({&t[3], &t[4], &t[5]}, size >> l));
  }
  TonalArtMap tam;
  tam.light = MipTexture::from_levels(std::move(light));
  tam.dark = MipTexture::from_levels(std::move(dark));
  tam.size = size;
  return tam;
}

float tone_mean(const TonalArtMap& tam, int tone, int level) {
  const MipTexture& m = tone < 3 ? tam.light : tam.dark;
  const Texture& t = m.level(level);
  const int ch = tone % 3;
  double sum = 0.0;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 0; x < t.width(); ++x) sum += double(t.read(x, y)[ch]);
  return float(sum / (double(t.width()) * t.height()));
}

}  // namespace xh
