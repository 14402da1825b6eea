// The 16-lane sampler alone, as hatching's fragment stage calls it: 4x4 blocks of pixels
// whose texture coordinate is an affine function of the pixel (the tonal art map's two
// textures, repeat), rotated, at 0.25 to 4 texels per pixel (or, in the _fixed cases, at
// 1.41: lambda 0.5, halfway between levels 0 and 1). Per block: all channels of both textures (two texture() calls), or two
// channels chosen per lane (texture_channels, what hatching takes); trilinear, or with
// no mipmaps (_bilinear: one footprint per sample; blocks over 2 texels per pixel then
// do not fit one window of texels). Compiled as the tile loops are, for AVX-512 where the
// machine has it. Each sample is a long chain of dependent steps, so these times are
// mostly latency: an optimization that shortens the chain shows here. The counter
// per_block is the time per 16-lane sample.
// Run: build/benchmarks/bench_sampler
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "npr/hatching.h"
#include "npr/tonal_art_map.h"
#include "rasterizer/sampler.h"

namespace {

// Plain arrays: a vfloat's alignment outside AVX-512 code is 16, and the AVX-512 loop
// would load it as 64-byte aligned.
struct Block {
  float u[16], v[16], dx[2], dy[2];
  int32_t which[2][16];
};

template <bool Spread> std::vector<Block> make_blocks(int n) {
  std::vector<Block> blocks(static_cast<size_t>(n));
  uint32_t seed = 12345;
  auto uniform = [&](float lo, float hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * float(seed >> 8) / float(1 << 24);
  };
  for (Block& b : blocks) {
    const float scale = std::exp2(Spread ? uniform(-2.0f, 2.0f) : 0.5f) / 256.0f, angle = uniform(0.0f, 6.2831853f);
    const float ux = scale * std::cos(angle), uy = scale * std::sin(angle);
    const float ox = uniform(-4.0f, 4.0f), oy = uniform(-4.0f, 4.0f);
    b.dx[0] = ux;
    b.dx[1] = uy;
    b.dy[0] = -uy;
    b.dy[1] = ux;
    const int tone = int(uniform(0.0f, 5.0f));
    for (int i = 0; i < xh::kLanes; ++i) {
      const float px = float(i & 3), py = float(i >> 2);
      b.u[i] = ox + px * ux - py * uy;
      b.v[i] = oy + px * uy + py * ux;
      // Tones tone and tone + 1, as hatching chooses them: channel 4 (k / 3) + k % 3.
      b.which[0][i] = tone + (tone > 2);
      b.which[1][i] = tone + 1 + (tone + 1 > 2);
    }
  }
  return blocks;
}

template <bool Chosen>
XH_INLINE float run_blocks(const xh::Sampler2D& a, const xh::Sampler2D& b, const std::vector<Block>& blocks) {
  xh::vfloat sum(0.0f);
  for (const Block& k : blocks) {
    xh::tvec2<xh::vfloat> uv, dx(xh::vfloat(k.dx[0]), xh::vfloat(k.dx[1])), dy(xh::vfloat(k.dy[0]), xh::vfloat(k.dy[1]));
    std::memcpy(&uv.x.v, k.u, sizeof(k.u));
    std::memcpy(&uv.y.v, k.v, sizeof(k.v));
    if constexpr (Chosen) {
      xh::vint which[2];
      std::memcpy(&which[0].v, k.which[0], sizeof(k.which[0]));
      std::memcpy(&which[1].v, k.which[1], sizeof(k.which[1]));
      xh::vfloat t[2];
      xh::texture_channels(a, b, uv, dx, dy, which, t);
      sum = sum + t[0] + t[1];
    } else {
      const xh::tvec4<xh::vfloat> ca = xh::texture(a, uv, dx, dy), cb = xh::texture(b, uv, dx, dy);
      sum = sum + ca.x + ca.y + ca.z + cb.x + cb.y + cb.z;
    }
  }
  return sum[0];
}
template <bool Chosen>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN float run_blocks_avx512(
    const xh::Sampler2D& a, const xh::Sampler2D& b, const std::vector<Block>& blocks) {
  return run_blocks<Chosen>(a, b, blocks);
}
template <bool Chosen>
XH_FLATTEN float run_blocks_generic(const xh::Sampler2D& a, const xh::Sampler2D& b, const std::vector<Block>& blocks) {
  return run_blocks<Chosen>(a, b, blocks);
}

template <bool Chosen, bool Mip = true, bool Spread = true>
void BM_Tones(benchmark::State& st) {
  const xh::TonalArtMap tam = xh::make_tonal_art_map(256);
  xh::Hatching hatching;  // its samplers, as the filter sets them up
  hatching.use_map(tam);
  xh::Sampler2D a = hatching.light_tones, b = hatching.dark_tones;
  if (!Mip) a.state.mip_filter = b.state.mip_filter = xh::MipFilter::none;
  const std::vector<Block> blocks = make_blocks<Spread>(4096);
  for (auto _ : st) {
    benchmark::DoNotOptimize(xh::cpu_has_avx512() ? run_blocks_avx512<Chosen>(a, b, blocks)
                                                  : run_blocks_generic<Chosen>(a, b, blocks));
  }
  st.counters["per_block"] = benchmark::Counter(double(st.iterations()) * double(blocks.size()),
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Tones<false>)->Name("BM_Tones/all_channels")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Tones<true>)->Name("BM_Tones/two_chosen")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Tones<true, false>)->Name("BM_Tones/two_chosen_bilinear")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Tones<false, false>)->Name("BM_Tones/all_channels_bilinear")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Tones<true, true, false>)->Name("BM_Tones/two_chosen_fixed")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Tones<true, false, false>)->Name("BM_Tones/two_chosen_fixed_bilinear")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
