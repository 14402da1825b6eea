// The fuzz cases (issue 11), shared by the libFuzzer targets (fuzz_*.cpp) and the test
// that replays every input kept in tests/regressions/ (test_regressions.cpp). A case
// returns normally for an input that was handled as it must be, and throws
// std::logic_error naming the broken promise otherwise; sanitizers catch the rest.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/gltf.h"
#include "npr/frame.h"
#include "rasterizer/error.h"

namespace xh::fuzz {

// The glTF loader on arbitrary .gltf / .glb bytes: it loads, or throws xh::Error with one
// line naming the file. External URIs resolve nowhere (an empty folder).
inline void gltf_case(const uint8_t* data, size_t size) {
  const std::vector<unsigned char> bytes(data, data + size);
  GltfLimits limits;
  limits.max_file_bytes = 1 << 24;
  limits.max_vertices = 1 << 20;
  limits.max_triangles = 1 << 21;
  limits.max_image_pixels = 1 << 22;
  try {
    const GltfScene s = load_gltf_bytes(bytes, "fuzz.gltf", "", limits);
    const Mesh m = s.merged();
    for (uint32_t i : m.indices) {
      if (i >= m.positions.size()) throw std::logic_error("a loaded mesh indexes past its vertices");
    }
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.find('\n') != std::string::npos) throw std::logic_error("an error of more than one line: " + msg);
    if (msg.rfind("fuzz.gltf", 0) != 0) throw std::logic_error("an error that does not name the file: " + msg);
  }
}

struct Reader {
  const uint8_t* p;
  size_t n;
  template <class T> T get() {
    T v{};
    const size_t k = n < sizeof(T) ? n : sizeof(T);
    std::memcpy(&v, p, k);
    p += k;
    n -= k;
    return v;
  }
};

// The draw path: the input becomes a mesh (positions, normals and uvs as raw floats: NaN,
// Inf, 1e38 and denormals included; indices), a filter chain and parameter values set as
// --set takes them (bad ones refused with xh::Error), rendered at 32x24 through every
// pass of the chain, on 1 and 2 threads to the same bytes.
inline void draw_case(const uint8_t* data, size_t size) {
  static const char* const chains[] = {"diffuse", "toon", "rim", "gooch", "hatching", "toon+outlines", "diffuse+sobel",
                                       "gooch+sobel", "diffuse+pixelation", "hatching+outlines+sobel+pixelation"};
  Reader r{data, size};
  const uint8_t chain_index = r.get<uint8_t>();
  const uint8_t nverts = r.get<uint8_t>();
  const uint8_t ntris = r.get<uint8_t>();
  Mesh m;
  for (int i = 0; i < nverts; ++i) {
    glm::vec3 p, n;
    for (int k = 0; k < 3; ++k) p[k] = r.get<float>();
    for (int k = 0; k < 3; ++k) n[k] = r.get<float>();
    m.positions.push_back(p);
    m.normals.push_back(n);
    const float u = r.get<float>(), v = r.get<float>();
    m.uvs.emplace_back(u, v);
  }
  for (int t = 0; t < ntris * 3 && nverts > 0; ++t) m.indices.push_back(r.get<uint8_t>() % nverts);
  FilterChain chain = FilterChain::parse(chains[chain_index % 10]);
  const std::vector<FilterChain::NamedParam> params = chain.params();
  for (int k = 0; k < 3 && r.n >= 5; ++k) {
    const auto& np = params[r.get<uint8_t>() % params.size()];
    const float v = r.get<float>();
    try {
      chain.set(np.filter + "." + np.ref.name + "=" + std::to_string(v));
    } catch (const Error&) {
    }
  }
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 32.0f / 24.0f);
  FilterChain again = chain;
  Renderer one(1), two(2);
  const Texture a = render_frame(one, s, chain, 32, 24);
  const Texture b = render_frame(two, s, again, 32, 24);
  if (a.bytes() != b.bytes()) throw std::logic_error("1 and 2 threads gave different bytes");
}

}  // namespace xh::fuzz
