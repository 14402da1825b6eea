// The stages of one frame, for students (see stages.h).
#include "npr/stages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "io/image.h"
#include "io/text.h"
#include "rasterizer/error.h"

namespace xh {

namespace {

uint32_t rgba(int r, int g, int b, int a = 255) {
  return uint32_t(r) | uint32_t(g) << 8 | uint32_t(b) << 16 | uint32_t(a) << 24;
}

Texture blank(int w, int h, uint32_t c) {
  Texture t(Format::rgba8, w, h);
  uint32_t* p = t.texels<uint32_t>();
  for (int y = 0; y < h; ++y) std::fill_n(p + size_t(y) * t.pitch(), w, c);
  return t;
}

void put(Texture& t, int x, int y, uint32_t c) {
  if (x >= 0 && y >= 0 && x < t.width() && y < t.height()) t.texels<uint32_t>()[size_t(y) * t.pitch() + x] = c;
}

// A distinct colour per (draw, primitive): a hash, kept away from white and black.
uint32_t false_color(uint32_t draw, uint32_t prim) {
  uint32_t h = prim * 0x9E3779B1u ^ draw * 0x85EBCA77u;
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  return rgba(40 + int(h & 0xFF) * 180 / 255, 40 + int(h >> 8 & 0xFF) * 180 / 255, 40 + int(h >> 16 & 0xFF) * 180 / 255);
}

// The wire stage: lines in clip space through the pipeline itself (clipped at the near
// plane as any line is), one colour per line.
struct WireProgram {
  template <class T> struct Attribs {
    tvec4<T> position;
    tvec3<T> color;
  };
  template <class T> struct Varyings {
    tvec3<T> color;
  };
  static constexpr const char* varying_decl = "vec3 color;";
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.color = in.color;
    gl_Position = in.position;
  }
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(in.color, T(1.0f));
  }
};

struct Wire {
  glm::vec4 a, b;
  glm::vec3 color;
};

Texture draw_wires(Renderer& r, const std::vector<Wire>& wires, int w, int h) {
  Texture t = blank(w, h, rgba(255, 255, 255));
  std::vector<WireProgram::Attribs<float>> v;
  v.reserve(wires.size() * 2);
  for (const Wire& e : wires) {
    for (const glm::vec4& p : {e.a, e.b}) {
      WireProgram::Attribs<float> a;
      a.position = tvec4<float>(p.x, p.y, p.z, p.w);
      a.color = tvec3<float>(e.color.x, e.color.y, e.color.z);
      v.push_back(a);
    }
  }
  if (v.empty()) return t;
  DrawState s;
  s.viewport = {0, 0, w, h};
  Framebuffer fb;
  fb.color[0] = &t;
  r.draw_arrays(s, fb, WireProgram{}, std::span<const WireProgram::Attribs<float>>(v), Topology::lines, 0, v.size());
  return t;
}

glm::vec4 clip_position(const DrawTrace& t, uint32_t v) {
  const float* p = t.vertex_out.data() + size_t(v) * t.vertex_stride;
  return glm::vec4(p[0], p[1], p[2], p[3]);
}

// Depth (window z) over the range the covered pixels span, near white, far black; the
// background (1.0, never written) dark blue.
Texture depth_image(const Texture& depth) {
  const int w = depth.width(), h = depth.height();
  float lo = 1.0f, hi = 0.0f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = depth.read_depth(x, y);
      if (d < 1.0f) lo = std::min(lo, d), hi = std::max(hi, d);
    }
  Texture t = blank(w, h, rgba(16, 24, 64));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = depth.read_depth(x, y);
      if (!(d < 1.0f)) continue;
      const float k = hi > lo ? (d - lo) / (hi - lo) : 0.0f;
      const int g = int(std::lround(235.0f - 200.0f * k));
      put(t, x, y, rgba(g, g, g));
    }
  return t;
}

// The G-buffer's two halves: normals as colour (n * 0.5 + 0.5), distance as grey.
Texture gbuffer_normals(const Texture& g) {
  Texture t = blank(g.width(), g.height(), rgba(0, 0, 0));
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      const glm::vec4 v = g.read(x, y);
      put(t, x, y, rgba(int(float_to_unorm8(v.x * 0.5f + 0.5f)), int(float_to_unorm8(v.y * 0.5f + 0.5f)),
                        int(float_to_unorm8(v.z * 0.5f + 0.5f))));
    }
  return t;
}
Texture gbuffer_distance(const Texture& g) {
  float hi = 0.0f;
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      const float d = g.read(x, y).w;
      if (std::isfinite(d) && d < 1e20f) hi = std::max(hi, d);
    }
  Texture t = blank(g.width(), g.height(), rgba(0, 0, 0));
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      const float d = g.read(x, y).w;
      const float k = hi > 0.0f && d < 1e20f ? std::min(d / hi, 1.0f) : 1.0f;
      const int c = int(std::lround(255.0f * (1.0f - k)));
      put(t, x, y, rgba(c, c, c));
    }
  return t;
}

const char* kind_name(PrimKind k) { return k == PrimKind::triangle ? "triangle" : k == PrimKind::line ? "line" : "point"; }

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string num(double v, int digits = 4) {
  char b[48];
  std::snprintf(b, sizeof(b), "%.*g", digits, v);
  return b;
}
std::string num(uint64_t v) { return std::to_string(v); }

uint32_t max_of(const std::vector<uint32_t>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }
uint64_t sum_of(const std::vector<uint32_t>& v) {
  uint64_t s = 0;
  for (uint32_t c : v) s += c;
  return s;
}

// The crop with the most pixels that ran only as helpers, never shaded: where the surface
// meets the background (ties: the lowest, then leftmost), on the 4x4 grid.
void pick_crop(const DrawTrace& t, int crop, int& cx, int& cy) {
  cx = cy = 0;
  if (t.width <= crop || t.height <= crop) return;
  // Summed-area table of those pixels.
  const int w = t.width, h = t.height;
  std::vector<uint64_t> sat(size_t(w + 1) * (h + 1), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t p = size_t(y) * w + x;
      const uint64_t only_helper = t.helpers[p] > 0 && t.shaded[p] == 0 ? 1 : 0;
      sat[size_t(y + 1) * (w + 1) + x + 1] = only_helper + sat[size_t(y) * (w + 1) + x + 1] + sat[size_t(y + 1) * (w + 1) + x] -
                                             sat[size_t(y) * (w + 1) + x];
    }
  uint64_t best = 0;
  for (int y = 0; y + crop <= h; y += 4)
    for (int x = 0; x + crop <= w; x += 4) {
      const uint64_t s = sat[size_t(y + crop) * (w + 1) + x + crop] - sat[size_t(y) * (w + 1) + x + crop] -
                         sat[size_t(y + crop) * (w + 1) + x] + sat[size_t(y) * (w + 1) + x];
      if (s > best) best = s, cx = x, cy = y;
    }
}

// The quads of a crop, zoomed: shaded pixels in the colour of the primitive that wrote
// them, pixels that ran only as helper lanes orange with a dark centre, pixel grid in light
// grey, 2x2 quads outlined in black.
Texture quad_view(const DrawTrace& t, int cx, int cy, int crop, int zoom) {
  const int n = std::min({crop, t.width - cx, t.height - cy});
  Texture img = blank(n * zoom + 1, n * zoom + 1, rgba(255, 255, 255));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const size_t p = size_t(cy + j) * t.width + cx + i;
      uint32_t c = rgba(255, 255, 255);
      const bool helper = t.helpers[p] > 0 && t.shaded[p] == 0;
      if (t.shaded[p] > 0) c = t.primitive[p] ? false_color(t.draw[p], t.primitive[p]) : rgba(150, 150, 150);
      else if (helper) c = rgba(255, 160, 40);
      for (int y = 0; y < zoom; ++y)
        for (int x = 0; x < zoom; ++x) {
          uint32_t k = c;
          const bool centre = std::abs(2 * x - zoom) <= zoom / 4 && std::abs(2 * y - zoom) <= zoom / 4;
          if (helper && centre) k = rgba(120, 60, 0);
          put(img, i * zoom + x, j * zoom + y, k);
        }
    }
  for (int k = 0; k <= n; ++k) {
    const uint32_t c = (cx + k) % 2 == 0 ? rgba(0, 0, 0) : rgba(200, 200, 200);
    const uint32_t r = (cy + k) % 2 == 0 ? rgba(0, 0, 0) : rgba(200, 200, 200);
    for (int s = 0; s <= n * zoom; ++s) {
      put(img, k * zoom, s, c);
      put(img, s, k * zoom, r);
    }
  }
  return img;
}

const char* kStyle = R"(body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}figure{display:inline-block;margin:0.5em 1em 0.5em 0;vertical-align:top}
figure img{max-width:520px;border:1px solid #ccc;image-rendering:pixelated}figcaption{font-size:0.85em;color:#555;max-width:520px}
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}td,th{border:1px solid #ddd;padding:2px 6px;text-align:right}
th{background:#f4f4f4}td.l,th.l{text-align:left}code{background:#f4f4f4;padding:0 3px}.swatch{display:inline-block;width:1em;height:1em;vertical-align:middle;border:1px solid #999}
#status{font-size:0.85em;color:#555}.scroll{overflow-x:auto})";

// Checks every image once the page has loaded, and records what it found where a
// headless browser's DOM dump shows it (the screenshot test reads it).
const char* kScript = R"(<script>
var errors = [];
window.addEventListener('error', function (e) { errors.push(e.message || 'error'); }, true);
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0, bad = [];
  for (var i = 0; i < imgs.length; ++i) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok; else bad.push(imgs[i].getAttribute('src'));
  }
  document.body.setAttribute('data-images', ok + ' of ' + imgs.length);
  document.body.setAttribute('data-errors', String(errors.length + bad.length));
  document.getElementById('status').textContent = ok + ' of ' + imgs.length + ' images shown' +
      (bad.length ? '; missing: ' + bad.join(', ') : '') + (errors.length ? '; errors: ' + errors.join('; ') : '');
});
</script>)";

}  // namespace

Texture heat_map(const std::vector<uint32_t>& counts, int w, int h, uint32_t max) {
  static const int stops[4][3] = {{49, 54, 149}, {116, 173, 209}, {254, 224, 144}, {215, 48, 39}};
  Texture t = blank(w, h, rgba(255, 255, 255));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint32_t c = counts[size_t(y) * w + x];
      if (c == 0) continue;
      const float k = max > 1 ? float(std::min(c, max) - 1) / float(max - 1) * 3.0f : 0.0f;
      const int i = std::min(int(k), 2);
      const float f = k - float(i);
      int v[3];
      for (int ch = 0; ch < 3; ++ch) v[ch] = int(std::lround(float(stops[i][ch]) + (float(stops[i + 1][ch]) - float(stops[i][ch])) * f));
      put(t, x, y, rgba(v[0], v[1], v[2]));
    }
  return t;
}

StagesReport write_stages(Renderer& r, const FrameScene& scene, FilterChain& chain, int w, int h, const std::string& dir,
                          const StagesOptions& o) {
  StagesReport rep;
  rep.image = render_frame(r, scene, chain, w, h, &rep.stats, nullptr, &rep.trace);
  const FrameTrace& ft = rep.trace;
  const Mesh& mesh = *scene.mesh;
  const FrameTrace::Pass* surface = nullptr;
  const FrameTrace::Pass* outlines = nullptr;
  for (const FrameTrace::Pass& p : ft.passes) {
    if (p.stage == "surface") surface = &p;
    if (p.stage == "outlines") outlines = &p;
  }
  if (!surface) throw Error("stages: internal: the frame has no surface pass");
  const DrawTrace& st = surface->trace;
  const int sw = st.width, sh = st.height;

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw Error("stages: cannot create the folder '" + dir + "'" + (ec ? ": " + ec.message() : ""));
  const std::filesystem::path root(dir);
  auto image = [&](const Texture& t, const std::string& name) {
    write_image(t, (root / name).string());
    rep.files.push_back(name);
    return name;
  };
  std::string html;
  auto figure = [&](const std::string& file, const std::string& caption) {
    html += "<figure><img src=\"" + html_escape(file) + "\" alt=\"" + html_escape(file) + "\"><figcaption>" + caption +
            "</figcaption></figure>\n";
  };
  auto table = [&](const std::vector<std::string>& head, const std::vector<std::vector<std::string>>& rows) {
    html += "<div class=scroll><table><tr>";
    for (size_t i = 0; i < head.size(); ++i) html += std::string(i ? "<th>" : "<th class=l>") + html_escape(head[i]) + "</th>";
    html += "</tr>\n";
    for (const auto& row : rows) {
      html += "<tr>";
      for (size_t i = 0; i < row.size(); ++i) {
        // Numbers to the right, words to the left.
        char* end = nullptr;
        (void)std::strtod(row[i].c_str(), &end);
        const bool number = i > 0 && !row[i].empty() && end && *end == 0;
        html += std::string(number ? "<td>" : "<td class=l>") + html_escape(row[i]) + "</td>";
      }
      html += "</tr>\n";
    }
    html += "</table></div>\n";
  };

  // ---- header: the scene, the chain and its parameters ----
  html += "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>crosshatch stages: " + html_escape(chain.name()) +
          "</title><style>" + kStyle + "</style></head>\n<body>\n";
  html += "<h1>One frame, stage by stage: " + html_escape(chain.name()) + " on " + html_escape(o.scene_name) + "</h1>\n";
  html += "<p id=status>checking images...</p>\n";
  html += "<p>Every image on this page is what a stage of the CPU pipeline produced for this frame (" + std::to_string(w) + "x" +
          std::to_string(h) + (sw != w ? ", the scene passes at pixelation's block resolution " + std::to_string(sw) + "x" + std::to_string(sh) : "") +
          ", " + std::to_string(mesh.triangle_count()) + " triangles, " + std::to_string(r.threads()) +
          " threads), in the order a GL implementation runs them: vertex stage, primitive assembly, geometry stage, "
          "rasterization, fragment stage, post passes. The final image is the same bytes <code>crosshatch render</code> writes.</p>\n";
  {
    std::vector<std::vector<std::string>> rows;
    for (const FilterChain::NamedParam& p : chain.params()) {
      if (!chain.has(p.filter)) continue;
      rows.push_back({p.filter + "." + p.ref.name, param_value(p.ref), param_range(p.ref), p.ref.help});
    }
    html += "<h2>The filter's parameters</h2>\n<p>The uniforms of the chain's programs (set with <code>--set FILTER.NAME=VALUE</code>):</p>\n";
    table({"parameter", "value", "range", "what it does"}, rows);
  }

  // ---- vertex stage ----
  {
    // Every edge once, by its two vertex indices.
    std::vector<uint64_t> keys;
    keys.reserve(mesh.indices.size());
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = mesh.indices[t + k], b = mesh.indices[t + (k + 1) % 3];
        keys.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
      }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::vector<Wire> wires;
    for (uint64_t k : keys) wires.push_back({clip_position(st, uint32_t(k >> 32)), clip_position(st, uint32_t(k)), glm::vec3(0.15f, 0.2f, 0.35f)});
    image(draw_wires(r, wires, sw, sh), "vertex_wireframe.png");
    const std::vector<std::string> names = glsl_decl_components(st.vertex_decl);
    std::vector<std::string> head = {"vertex", "gl_Position.x", "gl_Position.y", "gl_Position.z", "gl_Position.w"};
    for (int k = 0; k + 4 < st.vertex_stride; ++k) head.push_back(k < int(names.size()) ? names[size_t(k)] : "out[" + std::to_string(k) + "]");
    // Summary over every shaded vertex; the first rows as a table and a CSV file.
    const int cols = st.vertex_stride;
    std::vector<double> lo(size_t(cols), INFINITY), hi(size_t(cols), -INFINITY), sum(size_t(cols), 0.0);
    uint64_t shaded = 0;
    std::string csv;
    for (size_t i = 0; i < head.size(); ++i) csv += (i ? "," : "") + head[i];
    csv += "\n";
    std::vector<std::vector<std::string>> rows;
    for (size_t v = 0; v < st.vertex_shaded.size(); ++v) {
      if (!st.vertex_shaded[v]) continue;
      const float* p = st.vertex_out.data() + v * size_t(cols);
      for (int c = 0; c < cols; ++c) {
        lo[size_t(c)] = std::min(lo[size_t(c)], double(p[c]));
        hi[size_t(c)] = std::max(hi[size_t(c)], double(p[c]));
        sum[size_t(c)] += double(p[c]);
      }
      if (shaded < uint64_t(o.vertex_rows)) {
        csv += std::to_string(v);
        for (int c = 0; c < cols; ++c) {
          char b[32];
          std::snprintf(b, sizeof(b), ",%.9g", double(p[c]));
          csv += b;
        }
        csv += "\n";
      }
      if (shaded < uint64_t(o.table_rows)) {
        std::vector<std::string> row{std::to_string(v)};
        for (int c = 0; c < cols; ++c) row.push_back(num(p[c]));
        rows.push_back(row);
      }
      ++shaded;
    }
    write_text_file((root / "vertices.csv").string(), csv, "stages");
    rep.files.push_back("vertices.csv");
    for (const char* s : {"min", "max", "mean"}) {
      std::vector<std::string> row{std::string("<") + s + ">"};
      for (int c = 0; c < cols; ++c) {
        const double v = std::string(s) == "min" ? lo[size_t(c)] : std::string(s) == "max" ? hi[size_t(c)] : sum[size_t(c)] / double(std::max<uint64_t>(shaded, 1));
        row.push_back(num(v));
      }
      rows.push_back(row);
    }
    html += "<h2>1. Vertex stage</h2>\n<p>The vertex stage runs once per vertex the draw references (" + num(shaded) +
            " here, 16 at a time) and writes <code>gl_Position</code> in clip space and the outputs the fragment stage will "
            "interpolate: <code>" + html_escape(st.vertex_decl) +
            "</code>. Nothing is on screen yet; the wireframe below joins the clip-space positions of every triangle's corners, "
            "drawn through the same clipping and viewport transform the triangles get.</p>\n";
    figure("vertex_wireframe.png", "The mesh after the vertex stage: every triangle edge at its gl_Position.");
    html += "<p>The first " + std::to_string(rows.size() - 3) + " shaded vertices and, below them, each output's minimum, maximum and mean over all " +
            num(shaded) + " (the first " + std::to_string(std::min<uint64_t>(shaded, uint64_t(o.vertex_rows))) +
            " are in <a href=\"vertices.csv\">vertices.csv</a>):</p>\n";
    table(head, rows);
  }

  // ---- primitive assembly: the adjacency audit ----
  {
    std::vector<uint32_t> adj;
    std::vector<AdjacencyEdge> edges;
    rep.adjacency = build_adjacency(mesh.indices, mesh.positions, adj, {}, &edges);
    const AdjacencyReport& a = rep.adjacency;
    struct KindStyle {
      EdgeKind kind;
      glm::vec3 color;
      const char* name;
      const char* what;
      size_t count;
    };
    const size_t degenerate_edges = size_t(std::count_if(edges.begin(), edges.end(), [](const AdjacencyEdge& e) { return e.kind == EdgeKind::degenerate; }));
    const KindStyle kinds[] = {
        {EdgeKind::interior, {0.82f, 0.82f, 0.82f}, "interior", "two triangles, the same two vertices", a.interior_edges - a.seam_edges},
        {EdgeKind::seam, {0.1f, 0.35f, 0.95f}, "welded (seam)", "two triangles, different vertices at the same positions (UV or normal seams)", a.seam_edges},
        {EdgeKind::border, {0.9f, 0.1f, 0.1f}, "border", "one triangle only: a hole or an open rim", a.border_edges},
        {EdgeKind::nonmanifold, {0.85f, 0.0f, 0.85f}, "non-manifold", "three or more triangles", a.nonmanifold_edges},
        {EdgeKind::degenerate, {1.0f, 0.55f, 0.0f}, "of a degenerate triangle", "two corners at one point", degenerate_edges},
    };
    std::vector<Wire> wires;
    for (const KindStyle& k : kinds) {  // drawn in this order: the rare kinds on top
      for (const AdjacencyEdge& e : edges) {
        if (e.kind == k.kind) wires.push_back({clip_position(st, e.a), clip_position(st, e.b), k.color});
      }
    }
    image(draw_wires(r, wires, sw, sh), "assembly_adjacency.png");
    html += "<h2>2. Primitive assembly</h2>\n<p>Assembly groups the vertex stage's outputs into primitives: triangles for the surface (" +
            num(uint64_t(a.triangles)) + "), and for the outline pass <code>GL_TRIANGLES_ADJACENCY</code>, six vertices per triangle: its "
            "corners and, across each edge, the far corner of the neighbour. Neighbours are found by position, welding vertices "
            "that share one (" + num(uint64_t(a.welded_vertices)) + " of " + num(uint64_t(a.vertices)) +
            " vertices were welded). An edge without exactly one neighbour gets the triangle itself, mirrored, so the geometry stage never "
            "reads garbage. The audit shows which edges are which:</p>\n";
    figure("assembly_adjacency.png", "Edges by kind (colours in the table).");
    std::vector<std::vector<std::string>> rows;
    html += "<table><tr><th class=l>edge</th><th>count</th><th class=l>meaning</th></tr>\n";
    for (const KindStyle& k : kinds) {
      char sw_[64];
      std::snprintf(sw_, sizeof(sw_), "#%02x%02x%02x", int(k.color.x * 255.0f), int(k.color.y * 255.0f), int(k.color.z * 255.0f));
      html += std::string("<tr><td class=l><span class=swatch style=\"background:") + sw_ + "\"></span> " + k.name + "</td><td>" +
              num(uint64_t(k.count)) + "</td><td class=l>" + k.what + "</td></tr>\n";
    }
    html += "</table>\n";
  }

  // ---- geometry stage ----
  if (outlines) {
    const DrawTrace& gt = outlines->trace;
    std::vector<Wire> wires;
    for (size_t p = 0; p + 1 < gt.geometry_prims.size(); p += size_t(gt.geometry_per_prim)) {
      auto at = [&](uint32_t v) {
        const float* q = gt.geometry_out.data() + size_t(v) * gt.geometry_stride;
        return glm::vec4(q[0], q[1], q[2], q[3]);
      };
      wires.push_back({at(gt.geometry_prims[p]), at(gt.geometry_prims[p + 1]), glm::vec3(0.0f)});
    }
    image(draw_wires(r, wires, sw, sh), "geometry_emitted.png");
    std::vector<uint64_t> per(gt.geometry_inputs, 0);
    for (uint32_t s : gt.geometry_source)
      if (s < per.size()) ++per[s];
    for (uint64_t n : per) {
      if (rep.emits_per_input.size() <= n) rep.emits_per_input.resize(n + 1, 0);
      ++rep.emits_per_input[n];
    }
    html += "<h2>3. Geometry stage</h2>\n<p>The outline program's geometry stage runs once per triangle with its adjacency (" +
            num(gt.geometry_inputs) + " invocations). It emits a line along each edge where the triangle faces the eye and its "
            "neighbour does not: the silhouette. These are all " + num(uint64_t(gt.geometry_source.size())) +
            " lines it emitted, before any depth test (hidden ones included):</p>\n";
    figure("geometry_emitted.png", "The geometry stage's output alone: every emitted line.");
    std::vector<std::vector<std::string>> rows;
    for (size_t n = 0; n < rep.emits_per_input.size(); ++n) rows.push_back({std::to_string(n) + " lines", num(rep.emits_per_input[n])});
    html += "<p>Lines emitted per input triangle:</p>\n";
    table({"emitted", "triangles"}, rows);
  } else {
    html += "<h2>3. Geometry stage</h2>\n<p>This chain has no geometry stage (add <code>+outlines</code> for the silhouette program's).</p>\n";
  }

  // ---- rasterization ----
  {
    image(heat_map(st.rasterized, sw, sh, std::max<uint32_t>(max_of(st.rasterized), 1)), "raster_coverage.png");
    image(heat_map(st.shaded, sw, sh, std::max<uint32_t>(max_of(st.shaded), 1)), "raster_overdraw.png");
    pick_crop(st, o.crop, rep.crop_x, rep.crop_y);
    image(quad_view(st, rep.crop_x, rep.crop_y, o.crop, o.zoom), "raster_quads.png");
    const FrameTrace::Image* depth = nullptr;
    for (const FrameTrace::Image& i : surface->outputs)
      if (i.name == "depth") depth = &i;
    if (depth) image(depth_image(depth->texture), "raster_depth.png");
    Texture prim = blank(sw, sh, rgba(255, 255, 255));
    for (int y = 0; y < sh; ++y)
      for (int x = 0; x < sw; ++x) {
        const size_t p = size_t(y) * sw + x;
        if (st.primitive[p]) put(prim, x, y, false_color(st.draw[p], st.primitive[p]));
      }
    image(prim, "raster_primitives.png");
    const DrawStats& d = surface->draw;
    html += "<h2>4. Rasterization</h2>\n<p>Clipping, culling and setup turn " + num(d.primitives_in) + " triangles into " +
            num(d.primitives_setup) + " records: " + num(d.primitives_clipped_away) + " were clipped away whole, " +
            num(d.primitives_clipped) + " were cut by a clip plane, " + num(d.primitives_culled) + " were culled by their facing and " +
            num(d.primitives_empty) + " covered no pixel centre. Each record is binned into the 64x64 tiles it touches; "
            "each tile then walks its primitives in submission order and tests 4x4 blocks of pixel centres against the "
            "triangle's edge functions (GL 4.5 §14.6.1's top-left rule decides centres exactly on an edge).</p>\n";
    figure("raster_coverage.png", "Coverage: how many primitives covered each pixel centre, before any depth test (white: none; blue 1 to red " +
                                      num(uint64_t(std::max<uint32_t>(max_of(st.rasterized), 1))) + ").");
    figure("raster_overdraw.png", "Overdraw: fragments shaded per pixel, after the early depth test (max " +
                                      num(uint64_t(max_of(st.shaded))) + "; " + num(sum_of(st.shaded)) + " in all, the frame's fragment count).");
    figure("raster_quads.png", "Pixels " + std::to_string(rep.crop_x) + ".." + std::to_string(rep.crop_x + o.crop - 1) + " x " +
                                   std::to_string(rep.crop_y) + ".." + std::to_string(rep.crop_y + o.crop - 1) +
                                   " (y up), zoomed: shaded pixels in their primitive's colour, 2x2 quads outlined in black. "
                                   "Orange: pixels outside every primitive that still ran as helper lanes, so that derivatives (dFdx, a "
                                   "texture's level of detail) exist in every quad. Inside the surface, pixels run as helpers for the "
                                   "neighbouring triangles too: " + num(surface->draw.helper_fragments) + " helper lanes in all, against " +
                                   num(surface->draw.fragments) + " fragments.");
    if (depth) figure("raster_depth.png", "The depth buffer, normalized over the range the surface spans (near light, far dark; background blue).");
    figure("raster_primitives.png", "The primitive that wrote each pixel (gl_PrimitiveID), in false colour.");
    table({"counter", "value"},
          {{"fragments shaded", num(d.fragments)},
           {"helper lanes", num(d.helper_fragments)},
           {"rejected by the early depth test", num(d.early_depth_rejects)},
           {"discarded", num(d.fragments_discarded)},
           {"rejected by the late depth test", num(d.late_depth_rejects)},
           {"written", num(d.fragments_written)}});
  }

  // ---- fragment stage: every attachment ----
  html += "<h2>5. Fragment stage</h2>\n<p>The fragment stage runs once per covered pixel that passed the early depth test, "
          "16 lanes at a time (a 4x4 block), on the interpolated outputs of the vertex stage (perspective-correct, GL 4.5 eq. 14.9), "
          "and writes the colour attachments:</p>\n";
  for (const FrameTrace::Pass& p : ft.passes) {
    if (p.stage == "post") continue;
    for (const FrameTrace::Image& i : p.outputs) {
      if (i.name == "depth") continue;
      const std::string base = "fragment_" + std::to_string(&p - ft.passes.data()) + "_" + p.stage;
      if (i.texture.format() == Format::rgba32f) {
        figure(image(gbuffer_normals(i.texture), base + "_normals.png"), "G-buffer xyz: the eye-space normal, as colour (n * 0.5 + 0.5).");
        figure(image(gbuffer_distance(i.texture), base + "_distance.png"), "G-buffer w: the distance to the eye (near white, far black).");
      } else {
        figure(image(i.texture, base + ".png"), "The " + html_escape(p.name) + " pass's colour attachment after it (" +
                                                    num(p.draw.fragments) + " fragments shaded, " + std::to_string(p.draws) + " draws).");
      }
    }
  }

  // ---- post passes ----
  html += "<h2>6. Post passes</h2>\n";
  bool any_post = false;
  for (const FrameTrace::Pass& p : ft.passes) {
    if (p.stage != "post") continue;
    any_post = true;
    const std::string base = "post_" + std::to_string(&p - ft.passes.data()) + "_" + (p.name == "sobel" ? "sobel" : p.name == "pixelation mean" ? "pixelation_mean" : "pixelation_upscale");
    html += "<h3>" + html_escape(p.name) + "</h3>\n<p>A fragment stage over the whole viewport (one triangle covering it): " +
            num(p.draw.fragments) + " fragments, each reading the input textures at its own coordinate and its neighbours.</p>\n";
    for (const FrameTrace::Image& i : p.inputs) {
      if (i.texture.format() == Format::rgba32f) figure(image(gbuffer_normals(i.texture), base + "_in_gbuffer.png"), "Input: the G-buffer's normals.");
      else figure(image(i.texture, base + "_in_" + i.name + ".png"), "Input: " + html_escape(i.name) + ".");
    }
    for (const FrameTrace::Image& i : p.outputs) figure(image(i.texture, base + "_out.png"), "Output.");
  }
  if (!any_post) html += "<p>This chain has no post pass (add <code>+sobel</code> or <code>+pixelation</code>).</p>\n";

  // ---- final ----
  image(rep.image, "final.png");
  html += "<h2>7. Final image</h2>\n";
  figure("final.png", "What <code>crosshatch render</code> writes for this scene and chain.");

  // ---- counters of every pass ----
  {
    std::vector<std::vector<std::string>> rows;
    for (const FrameTrace::Pass& p : ft.passes) {
      const DrawStats& d = p.draw;
      rows.push_back({p.name, num(d.vertices_shaded), num(d.primitives_in), num(d.primitives_clipped_away), num(d.primitives_culled),
                      num(d.geometry_vertices), num(d.primitives_setup), num(d.fragments), num(d.helper_fragments),
                      num(d.early_depth_rejects + d.late_depth_rejects), num(d.fragments_written),
                      num(1e3 * (d.seconds_vertex + d.seconds_geometry + d.seconds_setup + d.seconds_raster), 3)});
    }
    html += "<h2>Counters</h2>\n<p>Per pass (also in <a href=\"stats.json\">stats.json</a>; <code>crosshatch render --stats</code> prints them for any frame):</p>\n";
    table({"pass", "vertices", "prims in", "clipped away", "culled", "gs emits", "set up", "fragments", "helpers", "depth rejects", "written", "ms"}, rows);
  }
  std::string json = "{\"scene\": \"" + json_escape(o.scene_name) + "\", \"filter\": \"" + chain.name() + "\", \"width\": " + std::to_string(w) +
                     ", \"height\": " + std::to_string(h) + ", \"passes\": [";
  for (size_t i = 0; i < ft.passes.size(); ++i) {
    const FrameTrace::Pass& p = ft.passes[i];
    json += std::string(i ? "," : "") + "\n  " +
            pass_stats_json(p.name, p.draw, ", \"draws\": " + std::to_string(p.draws) + ", \"overdraw_sum\": " + num(sum_of(p.trace.shaded)));
  }
  json += "\n]}\n";
  write_text_file((root / "stats.json").string(), json, "stages");
  rep.files.push_back("stats.json");

  html += std::string(kScript) + "\n</body></html>\n";
  write_text_file((root / "index.html").string(), html, "stages");
  rep.files.push_back("index.html");
  return rep;
}

std::string describe_probe(const FrameTrace& ft, const Texture& image, int x, int y) {
  std::string out;
  char b[512];
  const glm::vec4 c = image.read(x, y);
  std::snprintf(b, sizeof(b), "pixel (%d, %d) (window coordinates, y up; row %d from the top of the image): final colour %d %d %d %d\n", x, y,
                image.height() - 1 - y, int(float_to_unorm8(c.x)), int(float_to_unorm8(c.y)), int(float_to_unorm8(c.z)), int(float_to_unorm8(c.w)));
  out += b;
  std::string last_writer = "none (the clear colour)";
  for (const FrameTrace::Pass& p : ft.passes) {
    const DrawTrace& t = p.trace;
    if (t.probe_x < 0) continue;
    std::snprintf(b, sizeof(b), "pass %s: pixel (%d, %d) of its %dx%d target, %zu fragments\n", p.name.c_str(), t.probe_x, t.probe_y, t.width,
                  t.height, t.probe.size());
    out += b;
    const std::vector<std::string> names = glsl_decl_components(t.fragment_decl);
    for (size_t i = 0; i < t.probe.size(); ++i) {
      const FragmentRecord& f = t.probe[i];
      std::snprintf(b, sizeof(b), "  %zu. draw %d, %s %u (%s)%s, gl_FragCoord (%.9g, %.9g, %.9g", i + 1, f.draw,
                    kind_name(f.kind), f.primitive,
                    f.front ? "front facing" : "back facing", f.helpers_in_quad ? ", quad with helper lanes" : "", double(f.frag_coord[0]),
                    double(f.frag_coord[1]), double(f.frag_coord[2]));
      out += b;
      // gl_FragCoord.w (1/w) is interpolated only for fragments that reach the fragment stage.
      if (f.fate != FragmentRecord::Fate::early_depth_fail) {
        std::snprintf(b, sizeof(b), ", %.9g", double(f.frag_coord[3]));
        out += b;
      }
      out += ")\n";
      if (!f.varyings.empty()) {
        out += "     in:";
        for (size_t k = 0; k < f.varyings.size(); ++k) {
          std::snprintf(b, sizeof(b), " %s=%.9g", k < names.size() ? names[k].c_str() : ("in[" + std::to_string(k) + "]").c_str(), double(f.varyings[k]));
          out += b;
        }
        out += "\n";
      }
      if (!f.outputs.empty()) {
        out += "     out:";
        for (size_t j = 0; j + 3 < f.outputs.size(); j += 4) {
          std::snprintf(b, sizeof(b), " color[%zu]=(%.9g, %.9g, %.9g, %.9g)", j / 4, double(f.outputs[j]), double(f.outputs[j + 1]),
                        double(f.outputs[j + 2]), double(f.outputs[j + 3]));
          out += b;
        }
        out += "\n";
      }
      if (f.depth_tested) {
        std::snprintf(b, sizeof(b), "     depth test: %.9g against stored %.9g: %s\n", double(f.depth), double(f.depth_before),
                      f.fate == FragmentRecord::Fate::early_depth_fail || f.fate == FragmentRecord::Fate::late_depth_fail ? "failed" : "passed");
        out += b;
      } else {
        out += "     no depth test\n";
      }
      std::snprintf(b, sizeof(b), "     -> %s\n", fate_name(f.fate));
      out += b;
      if (f.fate == FragmentRecord::Fate::written) {
        std::snprintf(b, sizeof(b), "pass %s, draw %d, %s %u", p.name.c_str(), f.draw, kind_name(f.kind),
                      f.primitive);
        last_writer = b;
      }
    }
  }
  out += "final colour written by: " + last_writer + "\n";
  return out;
}

}  // namespace xh
