// Visibility and outline checks against the Embree reference (see verify.h).
#include "npr/verify.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {

std::string OutlineReport::summary() const {
  char b[512];
  std::snprintf(b, sizeof(b),
                "%llu segments, %llu samples (%llu visible), %llu missing (%.3f%% of visible); %llu line pixels, "
                "%llu false (%.3f%%), %llu stray",
                (unsigned long long)segments, (unsigned long long)samples, (unsigned long long)visible_samples,
                (unsigned long long)missing, visible_samples ? 100.0 * double(missing) / double(visible_samples) : 0.0,
                (unsigned long long)line_pixels, (unsigned long long)false_pixels,
                line_pixels ? 100.0 * double(false_pixels) / double(line_pixels) : 0.0, (unsigned long long)stray_pixels);
  return b;
}

VerifyReport verify_frame(Renderer& r, const FrameScene& scene, int w, int h, const Outline& outline_params,
                          double relative_depth_tolerance) {
  if (!scene.mesh || scene.mesh->indices.empty()) throw Error("verify: the scene has no triangles to draw");
  const Mesh& mesh = *scene.mesh;
  const Transforms tf = make_transforms(scene.camera, scene.model, float(w) / float(h));
  std::vector<SurfaceAttribs<float>> verts;
  surface_vertices(mesh, false, glm::vec3(1.0f), verts);
  // gl_Position of every vertex, from the surface filters' own vertex stage.
  Diffuse surface;
  surface.set_transforms(tf);
  std::vector<glm::vec4> clip(verts.size());
  for (size_t i = 0; i < verts.size(); ++i) {
    Diffuse::Varyings<float> v;
    tvec4<float> p;
    surface.vertex(verts[i], v, p);
    clip[i] = glm::vec4(p.x, p.y, p.z, p.w);
  }
  VisibilityScene vs{clip, mesh.indices, scene.cull_back};
  VerifyReport rep;
  const ReferenceScene ref(vs, r.threads());
  rep.visibility = compare_visibility(vs, raster_visibility(r, vs, w, h), ref.visibility(w, h));

  // ---- outlines ----
  FilterChain chain = FilterChain::parse("diffuse+outlines");
  chain.outline = outline_params;
  chain.outline.line_color = glm::vec3(0.0f);
  chain.model_colors = false;
  chain.diffuse.diffuse = glm::vec3(0.9f, 0.9f, 0.9f);  // never the line colour: ambient keeps it above black
  const Texture frame = render_frame(r, scene, chain, w, h);
  auto ink = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && frame.texels<uint32_t>()[size_t(y) * size_t(frame.pitch()) + size_t(x)] == 0xFF000000u;
  };
  std::vector<uint32_t> adj;
  build_adjacency(mesh.indices, mesh.positions, adj);
  Outline o = chain.outline;
  o.set_transforms(tf);
  GeometrySink sink;
  for (size_t p = 0; p + 5 < adj.size(); p += 6) {
    GeometryInputs<Outline::Varyings<float>, 6> in;
    for (int i = 0; i < 6; ++i) {
      tvec4<float> pos;
      o.vertex(verts[adj[p + size_t(i)]], in.v[i], pos);
      in.gl_in[i].gl_Position = pos;
    }
    in.gl_PrimitiveIDIn = int(p / 6);
    GeometryOutputs<Outline::GeomVaryings<float>> out(sink, GeometryOut::line_strip, Outline::max_vertices, in.gl_PrimitiveIDIn);
    o.geometry(in, out);
  }
  OutlineReport& ol = rep.outlines;
  ol.relative_depth_tolerance = relative_depth_tolerance;
  ol.segments = sink.prims.size() / 2;
  // Samples bucketed by pixel: bit 0 any sample, bit 1 a visible one.
  std::vector<uint8_t> cell(size_t(w) * size_t(h), 0);
  std::vector<std::pair<int, int>> missing_at;
  for (size_t s = 0; s + 1 < sink.prims.size(); s += 2) {
    const float* fa = &sink.verts[size_t(sink.prims[s]) * 4];
    const float* fb = &sink.verts[size_t(sink.prims[s + 1]) * 4];
    glm::dvec4 a(fa[0], fa[1], fa[2], fa[3]), b(fb[0], fb[1], fb[2], fb[3]);
    // Clip to -w <= z <= w (near, far) and w > 0, as the rasterizer clips lines.
    double t0 = 0.0, t1 = 1.0;
    auto clip_plane = [&](double da, double db) {  // keep d >= 0
      if (da < 0.0 && db < 0.0) return false;
      if (da < 0.0) t0 = std::max(t0, da / (da - db));
      else if (db < 0.0) t1 = std::min(t1, da / (da - db));
      return true;
    };
    if (!clip_plane(a.z + a.w, b.z + b.w) || !clip_plane(a.w - a.z, b.w - b.z) || !clip_plane(a.w - 1e-9, b.w - 1e-9) || t0 >= t1) continue;
    const glm::dvec4 ca = a + (b - a) * t0, cb = a + (b - a) * t1;
    auto window = [&](const glm::dvec4& c) { return glm::dvec2((c.x / c.w * 0.5 + 0.5) * w, (c.y / c.w * 0.5 + 0.5) * h); };
    const double len = glm::length(window(cb) - window(ca));
    const int n = int(std::min(std::ceil(len), 1e5)) + 1;
    for (int k = 0; k <= n; ++k) {
      // Evenly spaced in window space: the clip-space parameter of window fraction f.
      const double f = double(k) / double(n);
      const double t = f * ca.w / (f * ca.w + (1.0 - f) * cb.w);
      const glm::dvec4 c = ca + (cb - ca) * t;
      const glm::dvec2 p = window(c);
      const int px = int(std::floor(p.x)), py = int(std::floor(p.y));
      if (px < 0 || py < 0 || px >= w || py >= h) continue;
      ++ol.samples;
      const ReferenceScene::Hit hit = ref.cast(c.x / c.w, c.y / c.w);
      const bool visible = hit.prim == 0 || hit.w >= c.w * (1.0 - relative_depth_tolerance);
      uint8_t& cl = cell[size_t(py) * size_t(w) + size_t(px)];
      cl |= 1;
      if (!visible) continue;
      cl |= 2;
      ++ol.visible_samples;
      bool drawn = false;
      for (int dy = -1; dy <= 1 && !drawn; ++dy)
        for (int dx = -1; dx <= 1 && !drawn; ++dx) drawn = ink(px + dx, py + dy);
      if (!drawn) {
        ++ol.missing;
        missing_at.emplace_back(px, py);
      }
    }
  }
  ol.image = Texture(Format::rgba8, w, h);
  uint32_t* img = ol.image.texels<uint32_t>();
  const int radius = int(std::ceil(o.width_for(h) / 2.0f + 1.0f));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec4 c = frame.read(x, y);
      const uint32_t g = uint32_t(std::lround(200.0f + 55.0f * (c.r + c.g + c.b) / 3.0f));
      uint32_t colour = 0xFF000000u | g | g << 8 | g << 16;
      if (ink(x, y)) {
        ++ol.line_pixels;
        uint8_t near = 0;
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx) {
            const int sx = x + dx, sy = y + dy;
            if (sx >= 0 && sy >= 0 && sx < w && sy < h) near |= cell[size_t(sy) * size_t(w) + size_t(sx)];
          }
        if (near & 2) colour = 0xFF000000u;
        else if (near & 1) colour = 0xFF0000FFu, ++ol.false_pixels;  // red
        else colour = 0xFFFF00FFu, ++ol.stray_pixels;                 // magenta
      }
      img[size_t(y) * size_t(ol.image.pitch()) + size_t(x)] = colour;
    }
  for (const auto& [x, y] : missing_at) img[size_t(y) * size_t(ol.image.pitch()) + size_t(x)] = 0xFF00C000u;  // green
  return rep;
}

}  // namespace xh
