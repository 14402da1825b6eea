// Draw tracing (see trace.h).
#include "rasterizer/trace.h"

#include <cctype>
#include <sstream>

namespace xh {

const char* fate_name(FragmentRecord::Fate f) {
  switch (f) {
    case FragmentRecord::Fate::early_depth_fail: return "early depth test failed";
    case FragmentRecord::Fate::discarded: return "discarded";
    case FragmentRecord::Fate::late_depth_fail: return "depth test failed";
    case FragmentRecord::Fate::written: return "written";
  }
  return "?";
}

void trace_block(DrawTrace& tr, int draw, const BlockTrace& b) {
  const int w = tr.width, h = tr.height;
  for (int i = 0; i < 16; ++i) {
    const int x = b.bx + (i & 3), y = b.by + (i >> 2);
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    const size_t p = static_cast<size_t>(y) * w + x;
    const uint32_t bit = 1u << i;
    if (b.rasterized & bit) ++tr.rasterized[p];
    if (b.shaded & bit) ++tr.shaded[p];
    if (b.helpers & bit) ++tr.helpers[p];
    if (b.written & bit) {
      ++tr.written[p];
      tr.primitive[p] = b.tri->prim_id + 1;
      tr.draw[p] = static_cast<uint32_t>(draw) + 1;
    }
    if (x != tr.probe_x || y != tr.probe_y || !(b.rasterized & bit)) continue;
    FragmentRecord r;
    r.draw = draw;
    r.primitive = b.tri->prim_id;
    r.kind = b.tri->kind;
    r.front = b.tri->front;
    const uint32_t quad = 0x33u << ((i & 2) + 4 * (i >> 3 << 1));
    r.helpers_in_quad = (b.helpers & quad) != 0;
    r.frag_coord[0] = static_cast<float>(x) + 0.5f;
    r.frag_coord[1] = static_cast<float>(y) + 0.5f;
    r.frag_coord[2] = b.z[i];
    r.frag_coord[3] = b.frag_w ? b.frag_w[i] : 0.0f;
    r.depth_tested = b.depth_tested;
    r.depth_before = b.depth_before ? b.depth_before[i] : 0.0f;
    r.depth = b.depth ? b.depth[i] : b.z[i];
    if (!(b.shaded & bit)) r.fate = FragmentRecord::Fate::early_depth_fail;
    else if (!(b.kept & bit)) r.fate = FragmentRecord::Fate::discarded;
    else if (!(b.written & bit)) r.fate = FragmentRecord::Fate::late_depth_fail;
    else r.fate = FragmentRecord::Fate::written;
    if ((b.shaded & bit) && b.varyings) {
      for (int k = 0; k < b.K; ++k) r.varyings.push_back(b.varyings[k * 16 + i]);
    }
    if ((b.kept & bit) && b.colors) {
      for (int j = 0; j < b.N * 4; ++j) r.outputs.push_back(b.colors[j * 16 + i]);
    }
    tr.probe.push_back(std::move(r));
  }
}

std::vector<std::string> glsl_decl_components(const std::string& decl) {
  std::vector<std::string> out;
  std::string d = decl;
  for (char& c : d)
    if (c == ';') c = ' ';
  std::istringstream in(d);
  std::string word;
  int pending = 0;
  while (in >> word) {
    if (word == "flat" || word == "smooth" || word == "noperspective") continue;
    if (pending == 0) {
      pending = word == "float" ? 1 : word == "vec2" ? 2 : word == "vec3" ? 3 : word == "vec4" ? 4 : 0;
      if (pending == 0) return {};
      continue;
    }
    static const char* kSwizzle[] = {".x", ".y", ".z", ".w"};
    if (pending == 1) out.push_back(word);
    else
      for (int c = 0; c < pending; ++c) out.push_back(word + kSwizzle[c]);
    pending = 0;
  }
  return out;
}

}  // namespace xh
