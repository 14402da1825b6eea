// Tonal art maps (Praun, Hoppe, Webb and Finkelstein, "Real-Time Hatching", SIGGRAPH
// 2001): the six hatch tones of the cross-hatching filter, generated here instead of the
// seed's hand-drawn images.
//
// Tone k (0 lightest .. 5 darkest) at mip level l is white paper with pencil strokes drawn
// until the level's ink coverage reaches kToneCoverage[k]. Every level is drawn, not
// filtered: strokes keep their width in texels, so a distant surface (a small level) shows
// fewer, equally thin strokes at the same tone, instead of a grey blur. Strokes nest, as
// Praun's TAMs do: a tone holds every stroke of the lighter tones at the same level, and a
// level holds every stroke of the coarser levels at the same tone (one stroke sequence,
// each image draws a prefix of it). Tones 0-2 are hatched along u; from tone 3 strokes
// along v cross them.
//
// Levels below kMinDrawnLevelSize texels are box-filtered from the level above, where
// strokes would be wider than the texture.
//
// The six tones are packed three to a texture (R, G, B) as Praun does, so a fragment
// takes two samples, not six.
#pragma once

#include <array>

#include "rasterizer/sampler.h"

namespace xh {

inline constexpr int kHatchTones = 6;
inline constexpr std::array<float, kHatchTones> kToneCoverage = {0.08f, 0.18f, 0.30f, 0.45f, 0.62f, 0.80f};
inline constexpr int kMinDrawnLevelSize = 16;

struct TonalArtMap {
  MipTexture light;  // tones 0, 1, 2 in R, G, B (1 = paper, 0 = ink)
  MipTexture dark;   // tones 3, 4, 5
  int size = 0;
};

// Deterministic: the same size gives the same texels on every machine.
TonalArtMap make_tonal_art_map(int size = 256);

// The mean paper value of tone k at level l: the measured tone.
float tone_mean(const TonalArtMap& tam, int tone, int level);

}  // namespace xh
