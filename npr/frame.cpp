// The passes of a frame (see frame.h).
#include "npr/frame.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>

#include "io/text.h"
#include "io/torus.h"
#include "npr/gbuffer.h"
#include "npr/material.h"
#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

const std::vector<std::string> kSurfaces = {"diffuse", "toon", "rim", "gooch", "hatching"};
const std::vector<std::string> kPosts = {"sobel", "pixelation"};

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// The centre and radius of the sphere around the mesh's bounding box (radius >= 1e-6).
std::pair<glm::vec3, float> bounding_sphere(const Mesh& m) {
  glm::vec3 lo(0.0f), hi(0.0f);
  if (!m.positions.empty()) lo = hi = m.positions[0];
  for (const glm::vec3& p : m.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return {(lo + hi) * 0.5f, std::max(glm::length(hi - lo) * 0.5f, 1e-6f)};
}

}  // namespace

const TonalArtMap& shared_tonal_art_map() {
  static const TonalArtMap tam = make_tonal_art_map(256);
  return tam;
}

FramePlan plan_frame(const FrameScene& scene, const FilterChain& chain, int w, int h) {
  if (!scene.mesh) throw Error("render: no mesh");
  const Mesh& mesh = *scene.mesh;
  FramePlan p;
  const auto pixelation_it = std::find(chain.post.begin(), chain.post.end(), "pixelation");
  p.anchored = pixelation_it != chain.post.end() && chain.pixelation.anchored;
  p.pixel_size = chain.pixelation.pixelSize;
  p.sw = p.anchored ? (w + p.pixel_size - 1) / p.pixel_size : w;
  p.sh = p.anchored ? (h + p.pixel_size - 1) / p.pixel_size : h;
  p.tf = make_transforms(scene.camera, scene.model, float(w) / float(h));
  if (p.anchored) p.tf.PVM = pixelation_snap_matrix(p.tf.PVM, p.sw, p.sh) * p.tf.PVM;
  p.has_uvs = mesh.uvs.size() == mesh.positions.size();
  p.colored = chain.model_colors && mesh.colors.size() == mesh.positions.size();
  p.needs_gbuffer = chain.needs_gbuffer();
  p.hatching_coords = p.has_uvs ? chain.hatching.coords : 1;  // the documented fallback: screen space
  p.line_width = chain.outline.width_for(p.sh);
  // Lines get no polygon offset in GL (§14.6.5): the filled pass is pushed back instead.
  if (chain.outlines) p.offset = Outline::filled_pass_offset(p.line_width);
  if (p.needs_gbuffer) {
    // Only the G-buffer uses the scene's size, and finding it is a pass over every position
    // on one thread: 0.46 ms of each frame of the 1M-triangle torus (500k vertices).
    p.depth_scale = 1.0f / bounding_sphere(mesh).second;
    // The background is far away: one scene diameter behind the far side.
    p.gbuffer_clear = glm::vec4(0.0f, 0.0f, 0.0f,
                                (glm::length(scene.camera.eye - scene.camera.target) + 2.0f / p.depth_scale) * p.depth_scale);
  }
  return p;
}

bool part_textured(const Mesh& mesh, const Mesh::Part& part, const FramePlan& plan) {
  if (part.first + part.count > mesh.indices.size() || part.first % 3 != 0 || part.count % 3 != 0) {
    throw Error("render: a mesh part is outside the index buffer");
  }
  return plan.colored && part.texture >= 0 && size_t(part.texture) < mesh.textures.size() && plan.has_uvs &&
         mesh.textures[size_t(part.texture)].image;
}

const std::vector<std::string>& filter_names() {
  static const std::vector<std::string> names = {"diffuse",  "toon",     "rim",   "gooch",
                                                 "hatching", "outlines", "sobel", "pixelation"};
  return names;
}

FilterChain FilterChain::parse(const std::string& names) {
  FilterChain c;
  bool surface_named = false;
  std::vector<std::string> seen;
  size_t start = 0;
  while (true) {
    const size_t plus = names.find('+', start);
    const std::string n = names.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    std::string all;
    for (const std::string& f : filter_names()) all += (all.empty() ? "" : ", ") + f;
    if (!contains(filter_names(), n)) throw Error("--filter '" + names + "': unknown filter '" + n + "' (filters: " + all + ")");
    if (contains(seen, n)) throw Error("--filter '" + names + "': '" + n + "' is named twice");
    seen.push_back(n);
    if (contains(kSurfaces, n)) {
      if (surface_named) throw Error("--filter '" + names + "': two surface filters ('" + c.surface + "' and '" + n + "'); choose one");
      c.surface = n;
      surface_named = true;
    } else if (n == "outlines") {
      c.outlines = true;
    } else {
      c.post.push_back(n);
    }
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return c;
}

std::string FilterChain::name() const {
  std::string n = surface;
  if (outlines) n += "+outlines";
  for (const std::string& p : post) n += "+" + p;
  return n;
}

bool FilterChain::has(const std::string& filter) const {
  return surface == filter || (filter == "outlines" && outlines) || contains(post, filter);
}

glm::vec3 FilterChain::surface_color() const {
  if (surface == "diffuse") return diffuse.diffuse;
  if (surface == "toon") return toon.diffuse;
  if (surface == "rim") return rim.diffuse;
  if (surface == "gooch") return gooch.diffuse;
  return glm::vec3(1.0f);
}

std::vector<FilterChain::NamedParam> FilterChain::params() {
  std::vector<NamedParam> out;
  auto add = [&](const char* filter, std::vector<ParamRef> refs) {
    for (const ParamRef& r : refs) out.push_back({filter, r});
  };
  add(Diffuse::name, diffuse.params());
  add(Toon::name, toon.params());
  add(Rim::name, rim.params());
  add(Gooch::name, gooch.params());
  add(Hatching::name, hatching.params());
  add(Outline::name, outline.params());
  add(Sobel::name, sobel.params());
  add(Pixelation::name, pixelation.params());
  return out;
}

void FilterChain::set(const std::string& assignment) {
  const size_t eq = assignment.find('=');
  const size_t dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    throw Error("--set '" + assignment + "': expected FILTER.NAME=VALUE (e.g. toon.num_divisions=3)");
  }
  const std::string filter = assignment.substr(0, dot);
  const std::string name = assignment.substr(dot + 1, eq - dot - 1);
  const std::string value = assignment.substr(eq + 1);
  if (!contains(filter_names(), filter)) throw Error("--set '" + assignment + "': unknown filter '" + filter + "'");
  std::string known;
  for (const NamedParam& p : params()) {
    if (p.filter != filter) continue;
    if (name == p.ref.name) {
      set_param(p.ref, value, filter + "." + name);
      return;
    }
    known += (known.empty() ? "" : ", ") + std::string(p.ref.name);
  }
  throw Error("--set '" + assignment + "': " + filter + " has no parameter '" + name + "' (it has: " + known + ")");
}

std::string pass_stats_json(const std::string& name, const DrawStats& d, const std::string& extra) {
  auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  char b[1024];
  std::snprintf(b, sizeof(b),
                "\"vertices_shaded\": %llu, \"primitives_in\": %llu, \"geometry_invocations\": %llu, "
                "\"geometry_vertices\": %llu, \"geometry_vertices_ignored\": %llu, \"primitives_out\": %llu, "
                "\"primitives_clipped_away\": %llu, \"primitives_clipped\": %llu, \"primitives_culled\": %llu, "
                "\"primitives_empty\": %llu, \"primitives_setup\": %llu, \"blocks\": %llu, \"fragments\": %llu, "
                "\"helper_fragments\": %llu, \"early_depth_rejects\": %llu, \"fragments_discarded\": %llu, "
                "\"late_depth_rejects\": %llu, \"fragments_written\": %llu, "
                "\"vertex_ms\": %.4f, \"geometry_ms\": %.4f, \"setup_ms\": %.4f, \"raster_ms\": %.4f",
                u(d.vertices_shaded), u(d.primitives_in), u(d.geometry_invocations), u(d.geometry_vertices),
                u(d.geometry_vertices_ignored), u(d.primitives_out), u(d.primitives_clipped_away), u(d.primitives_clipped),
                u(d.primitives_culled), u(d.primitives_empty), u(d.primitives_setup), u(d.blocks), u(d.fragments),
                u(d.helper_fragments), u(d.early_depth_rejects), u(d.fragments_discarded), u(d.late_depth_rejects),
                u(d.fragments_written), 1e3 * d.seconds_vertex, 1e3 * d.seconds_geometry, 1e3 * d.seconds_setup,
                1e3 * d.seconds_raster);
  return "{\"pass\": \"" + json_escape(name) + "\", " + b + extra + "}";
}

uint64_t estimate_frame_bytes(const FilterChain& chain, int w, int h, uint64_t triangles) {
  uint64_t per_pixel = kFrameBytesPerPixel + kPostBytesPerPixel * chain.post.size();
  if (chain.needs_gbuffer()) per_pixel += kGBufferBytesPerPixel;
  return per_pixel * uint64_t(w) * uint64_t(h) + kFrameBytesPerTriangle * triangles;
}

FrameScene torus_benchmark_scene(const Mesh& torus) {
  FrameScene s;
  s.mesh = &torus;
  s.model = torus_benchmark_model();
  s.cull_back = true;
  return s;
}

Camera orbit_camera(const Mesh& m, float aspect, float azimuth, float elevation, float distance, float fov) {
  const auto [c, r] = bounding_sphere(m);
  Camera cam;
  cam.fov_y_degrees = fov;
  const float half = glm::radians(fov) * 0.5f;
  const float fit = std::min(std::sin(half), std::sin(half) * aspect);
  const float d = distance > 0.0f ? distance * r : r / fit * 1.02f;
  const float az = glm::radians(azimuth), el = glm::radians(elevation);
  const glm::vec3 dir(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  cam.target = c;
  cam.eye = c + dir * d;
  cam.up = std::abs(dir.y) > 0.999f ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
  cam.near_plane = std::max(d - r * 1.5f, d * 0.01f);
  cam.far_plane = d + r * 1.5f;
  return cam;
}

Camera gltf_camera(const GltfCamera& g, const Mesh& m) {
  Camera cam;
  const glm::dvec3 eye(g.world[3]);
  const glm::dvec3 forward = -glm::dvec3(g.world[2]), up = glm::dvec3(g.world[1]);
  if (!(glm::length(forward) > 0.0) || !(glm::length(up) > 0.0)) throw Error("camera '" + g.name + "': its node's transform is singular");
  cam.eye = glm::vec3(eye);
  cam.target = glm::vec3(eye + glm::normalize(forward));
  cam.up = glm::vec3(glm::normalize(up));
  cam.orthographic = g.orthographic;
  cam.fov_y_degrees = float(glm::degrees(g.yfov));
  cam.ortho_half_height = float(std::abs(g.ymag));
  cam.near_plane = float(g.znear);
  if (g.zfar > 0.0) {
    cam.far_plane = float(g.zfar);
  } else {
    const auto [c, r] = bounding_sphere(m);
    cam.far_plane = std::max(glm::length(c - cam.eye) + r * 1.01f, cam.near_plane * 2.0f);
  }
  return cam;
}

VertexArrays<SurfaceAttribs<float>> surface_arrays(const Mesh& mesh, bool use_model_colors,
                                                   const glm::vec3& constant_color) {
  using A = SurfaceAttribs<float>;
  const size_t n = mesh.positions.size();
  VertexArrays<A> va(n);
  va.array(&A::position, std::span<const glm::vec3>(mesh.positions));
  if (mesh.normals.size() == n) va.array(&A::normal, std::span<const glm::vec3>(mesh.normals));
  else va.constant(&A::normal, glm::vec3(0, 0, 1));
  if (mesh.uvs.size() == n) va.array(&A::uv, std::span<const glm::vec2>(mesh.uvs));
  else va.constant(&A::uv, glm::vec2(0.0f, 0.0f));
  if (use_model_colors && mesh.colors.size() == n) va.array(&A::color, std::span<const glm::vec3>(mesh.colors));
  else va.constant(&A::color, constant_color);
  return va;
}

void surface_vertices(const Mesh& mesh, bool use_model_colors, const glm::vec3& constant_color,
                      std::vector<SurfaceAttribs<float>>& out, Renderer* r) {
  // surface_arrays decides what each attribute is read from; this only interleaves it.
  const VertexArrays<SurfaceAttribs<float>> va = surface_arrays(mesh, use_model_colors, constant_color);
  const size_t n = va.size();
  out.resize(n);
  // In blocks on the renderer's threads where one is given: one thread filling the
  // 1M-triangle torus's 500k vertices took 2% of its frame, when every frame filled them.
  // A block of 4096 still splits the teapot's 5.4k.
  constexpr size_t kBlock = 4096;
  auto fill = [&](size_t block, int) {
    for (size_t i = block * kBlock, e = std::min(n, i + kBlock); i < e; ++i) out[i] = va.vertex(i);
  };
  const size_t blocks = (n + kBlock - 1) / kBlock;
  if (r) {
    r->parallel_for(blocks, fill);
  } else {
    for (size_t b = 0; b < blocks; ++b) fill(b, 0);
  }
}

const std::vector<uint32_t>& AdjacencyCache::get(const Mesh& m, bool* rebuilt) {
  const bool stale = of_indices_ != m.indices || of_positions_ != m.positions;
  if (stale) {
    build_adjacency(m.indices, m.positions, adjacency_);
    of_indices_ = m.indices;
    of_positions_ = m.positions;
  }
  if (rebuilt) *rebuilt = stale;
  return adjacency_;
}

Texture FrameCache::take(Format format, int width, int height) {
  for (size_t i = free_.size(); i-- > 0;) {
    if (free_[i].format() == format && free_[i].width() == width && free_[i].height() == height) {
      Texture t = std::move(free_[i]);
      free_.erase(free_.begin() + std::ptrdiff_t(i));
      return t;
    }
  }
  return Texture(format, width, height);
}

void FrameCache::recycle(Texture&& t) {
  if (t.empty()) return;
  constexpr size_t kKept = 8;  // a frame's targets: colour, depth, G-buffer, post passes
  if (free_.size() == kKept) free_.erase(free_.begin());
  free_.push_back(std::move(t));
}

Texture render_frame(Renderer& r, const FrameScene& scene, FilterChain& chain, int w, int h, FrameStats* stats,
                     FrameCache* cache, FrameTrace* trace) {
  // An empty mesh draws the background: nothing to shade is not an error here (the CLI
  // refuses a scene file without triangles, where it is most likely a mistake).
  const FramePlan plan = plan_frame(scene, chain, w, h);
  FrameCache local;
  FrameCache& fc = cache ? *cache : local;
  const Mesh& mesh = *scene.mesh;
  FrameStats st;
  const bool anchored = plan.anchored;
  const int ps = plan.pixel_size, sw = plan.sw, sh = plan.sh;
  const Transforms& tf = plan.tf;
  // Every pass reads the mesh's own arrays (no copy of them per frame).
  const VertexArrays<SurfaceAttribs<float>> verts = surface_arrays(mesh, chain.model_colors, chain.surface_color());
  const IndexBuffer ib{IndexType::u32, mesh.indices.data(), mesh.indices.size()};

  Texture color = fc.take(Format::rgba8, sw, sh), depth = fc.take(Format::depth32f, sw, sh);
  r.clear(color, glm::vec4(chain.background, 1.0f));
  r.clear_depth(depth, 1.0f);
  Framebuffer fb;
  fb.color[0] = &color;
  fb.depth = &depth;
  DrawState state;
  state.viewport = {0, 0, sw, sh};
  state.depth_test = true;
  state.cull = scene.cull_back ? CullFace::back : CullFace::none;
  if (chain.outlines) {
    state.polygon_offset = true;
    state.offset_factor = plan.offset.x;
    state.offset_units = plan.offset.y;
  }
  auto count = [&](const std::string& pass) {
    st.pass_stats.push_back({pass, r.last_draw()});
    st.fragments += r.last_draw().fragments;
    ++st.passes;
    if (trace) {
      FrameTrace::Pass& tp = trace->passes.back();
      ++tp.draws;
      tp.draw += r.last_draw();
    }
  };
  // Tracing: each pass's draws into its own DrawTrace; `low`: the pass runs at the block
  // resolution, where the probe is the block that holds the final image's pixel.
  if (trace) trace->passes.clear();
  auto begin_trace = [&](const std::string& name, const std::string& stage, bool low) {
    if (!trace) return;
    FrameTrace::Pass& tp = trace->passes.emplace_back();
    tp.name = name;
    tp.stage = stage;
    const bool in = trace->probe_x >= 0 && trace->probe_y >= 0 && trace->probe_x < w && trace->probe_y < h;
    tp.trace.probe_x = in ? (low ? trace->probe_x / ps : trace->probe_x) : -1;
    tp.trace.probe_y = in ? (low ? trace->probe_y / ps : trace->probe_y) : -1;
    r.set_trace(&tp.trace);
  };
  // Called only under `if (trace)`: its arguments are copies of the targets.
  auto end_trace = [&](std::vector<FrameTrace::Image> outputs, std::vector<FrameTrace::Image> inputs = {}) {
    r.set_trace(nullptr);
    trace->passes.back().outputs = std::move(outputs);
    trace->passes.back().inputs = std::move(inputs);
  };

  // ---- 1. surface ----
  // One draw per part of the mesh, as a GL application draws a glTF primitive per
  // material; textured parts with the BaseColorTextured variant of the filter. A filter
  // whose stages pass no surface colour (hatching: ink on paper) draws the mesh at once.
  auto surface = [&](auto& program) {
    using P = std::decay_t<decltype(program)>;
    program.set_transforms(tf);
    program.l_dir = chain.l_dir;
    if constexpr (requires(typename P::template Varyings<float> v) { v.diffuse; }) {
      if (!mesh.parts.empty()) {
        for (const Mesh::Part& part : mesh.parts) {
          const IndexBuffer pib{IndexType::u32, mesh.indices.data() + part.first, part.count};
          if (part_textured(mesh, part, plan)) {
            BaseColorTextured<P> tp(program);
            const Mesh::TextureRef& t = mesh.textures[size_t(part.texture)];
            tp.baseColorTexture = Sampler2D{t.image.get(), t.sampler};
            r.draw_elements(state, fb, tp, verts, Topology::triangles, pib);
          } else {
            r.draw_elements(state, fb, program, verts, Topology::triangles, pib);
          }
          count(chain.surface + " (part)");
        }
        return;
      }
    }
    r.draw_elements(state, fb, program, verts, Topology::triangles, ib);
    count(chain.surface);
  };

  begin_trace(chain.surface, "surface", anchored);
  if (chain.surface == "diffuse") surface(chain.diffuse);
  else if (chain.surface == "toon") surface(chain.toon);
  else if (chain.surface == "rim") surface(chain.rim);
  else if (chain.surface == "gooch") surface(chain.gooch);
  else if (chain.surface == "hatching") {
    // Ink on paper: the model's colours and textures are not drawn.
    chain.hatching.use_map(shared_tonal_art_map());
    const int coords = chain.hatching.coords;
    chain.hatching.coords = plan.hatching_coords;
    surface(chain.hatching);
    chain.hatching.coords = coords;
  }
  if (trace) end_trace({{"colour", color}, {"depth", depth}});

  // ---- 2. outlines ----
  if (chain.outlines) {
    const std::vector<uint32_t>& adj = fc.adjacency_.get(mesh);
    chain.outline.set_transforms(tf);
    DrawState ls;
    ls.viewport = state.viewport;
    ls.depth_test = true;
    ls.depth_func = CompareFunc::lequal;
    ls.depth_write = false;
    ls.line_width = plan.line_width;
    const IndexBuffer aib{IndexType::u32, adj.data(), adj.size()};
    begin_trace("outlines", "outlines", anchored);
    r.draw_elements(ls, fb, chain.outline, verts, Topology::triangles_adjacency, aib);
    count("outlines");
    if (trace) end_trace({{"colour", color}});
    st.lines += r.last_draw().primitives_out;
  }

  // ---- 3. G-buffer ----
  Texture gbuf, gdepth;
  const bool needs_gbuffer = plan.needs_gbuffer;
  if (needs_gbuffer) {
    gbuf = fc.take(Format::rgba32f, sw, sh);
    gdepth = fc.take(Format::depth32f, sw, sh);
    GBuffer g;
    g.set_transforms(tf);
    g.depth_scale = plan.depth_scale;
    r.clear(gbuf, plan.gbuffer_clear);
    r.clear_depth(gdepth, 1.0f);
    Framebuffer gfb;
    gfb.color[0] = &gbuf;
    gfb.depth = &gdepth;
    DrawState gs = state;
    gs.polygon_offset = false;
    begin_trace("gbuffer", "gbuffer", anchored);
    r.draw_elements(gs, gfb, g, verts, Topology::triangles, ib);
    count("gbuffer");
    if (trace) end_trace({{"gbuffer", gbuf}, {"depth", gdepth}});
  }

  // ---- 4. post passes ----
  // The draws' stages are timed above; the post passes whole (seconds_post).
  for (const FrameStats::Pass& p : st.pass_stats) {
    st.seconds_vertex += p.draw.seconds_vertex;
    st.seconds_geometry += p.draw.seconds_geometry;
    st.seconds_setup += p.draw.seconds_setup;
    st.seconds_raster += p.draw.seconds_raster;
  }
  const auto post_start = std::chrono::steady_clock::now();
  Texture current = std::move(color);
  for (const std::string& p : chain.post) {
    const bool low = anchored && current.width() != w;  // still at the block resolution
    const int pw = current.width(), ph = current.height();
    const MipTexture image = MipTexture::view(current);
    DrawState sobel_state;
    sobel_state.viewport = {0, 0, pw, ph};
    if (p == "sobel") {
      Texture out = fc.take(Format::rgba8, pw, ph);
      const MipTexture gview = needs_gbuffer ? MipTexture::view(gbuf) : MipTexture();
      chain.sobel.image = Sampler2D{&image, {}};
      chain.sobel.gbuffer = Sampler2D{needs_gbuffer ? &gview : nullptr, {}};
      sobel_state.textures = {&current, needs_gbuffer ? &gbuf : nullptr};
      Framebuffer pfb;
      pfb.color[0] = &out;
      begin_trace("sobel", "post", low);
      r.post(sobel_state, pfb, chain.sobel);
      count("sobel");
      if (trace) {
        std::vector<FrameTrace::Image> in{{"image", current}};
        if (needs_gbuffer) in.push_back({"gbuffer", gbuf});
        end_trace({{"colour", out}}, std::move(in));
      }
      fc.recycle(std::move(current));
      current = std::move(out);
    } else {  // pixelation
      Texture out = fc.take(Format::rgba8, w, h);
      DrawState up;
      up.viewport = {0, 0, w, h};
      PixelationUpscale upscale;
      upscale.pixelSize = ps;
      Texture means;
      MipTexture means_view;
      if (low) {
        // Anchored: the image already is the block means.
        means_view = MipTexture::view(current);
        up.textures = {&current};
      } else {
        means = fc.take(Format::rgba8, (pw + ps - 1) / ps, (ph + ps - 1) / ps);
        PixelationMean mean;
        mean.image = Sampler2D{&image, {}};
        mean.pixelSize = ps;
        DrawState ms;
        ms.viewport = {0, 0, means.width(), means.height()};
        ms.textures = {&current};
        Framebuffer mfb;
        mfb.color[0] = &means;
        begin_trace("pixelation mean", "post", true);
        r.post(ms, mfb, mean);
        count("pixelation mean");
        if (trace) end_trace({{"means", means}}, {{"image", current}});
        means_view = MipTexture::view(means);
        up.textures = {&means};
      }
      upscale.means = Sampler2D{&means_view, {}};
      Framebuffer ufb;
      ufb.color[0] = &out;
      begin_trace("pixelation upscale", "post", false);
      r.post(up, ufb, upscale);
      count("pixelation upscale");
      if (trace) end_trace({{"colour", out}}, {{"means", low ? current : means}});
      fc.recycle(std::move(means));
      fc.recycle(std::move(current));
      current = std::move(out);
    }
  }
  if (!chain.post.empty()) st.seconds_post = std::chrono::duration<double>(std::chrono::steady_clock::now() - post_start).count();
  if (current.width() != w || current.height() != h) {
    throw Error("render: internal: the frame ended at " + std::to_string(current.width()) + "x" +
                std::to_string(current.height()));
  }
  fc.recycle(std::move(depth));
  fc.recycle(std::move(gbuf));
  fc.recycle(std::move(gdepth));
  if (stats) *stats = st;
  return current;
}

}  // namespace xh
