// crosshatch: the command-line front end.
//
//   crosshatch render [--scene teapot[:N]|torus:NUxNV|FILE.gltf|FILE.glb] [--size WxH]
//                     [--threads N] [--path simd|scalar] [--outlines] [--line-width PX]
//                     [-o FILE.ppm]
//
// Errors (bad options, bad values, failed writes) print one line, "crosshatch: what",
// and exit with status 2 (usage) or 1 (everything else); no partial output is left.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "io/gltf.h"
#include "io/ppm.h"
#include "io/teapot.h"
#include "io/torus.h"
#include "npr/camera.h"
#include "npr/diffuse.h"
#include "npr/outline.h"
#include "rasterizer/adjacency.h"
#include "rasterizer/renderer.h"

namespace {

struct RenderOptions {
  std::string scene = "teapot";
  bool outlines = false;
  float line_width = 2.0f;
  std::string size = "1280x720";
  int threads = 0;
  std::string path = "simd";
  std::string output = "crosshatch.ppm";
};

void parse_size(const std::string& s, int& w, int& h) {
  char extra = 0;
  if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 1 || h < 1 ||
      w > xh::kMaxTextureSize || h > xh::kMaxTextureSize) {
    throw xh::Error("--size '" + s + "': expected WxH with 1.." +
                    std::to_string(xh::kMaxTextureSize) + " pixels per side");
  }
}

// The scene as one mesh in world space.
xh::Mesh load_scene(const std::string& scene) {
  if (scene == "teapot") return xh::make_teapot();
  if (scene.rfind("teapot:", 0) == 0) {
    char extra = 0;
    int n = 0;
    if (std::sscanf(scene.c_str() + 7, "%d%c", &n, &extra) != 1) {
      throw xh::Error("--scene '" + scene + "': expected teapot:N (subdivisions per patch)");
    }
    return xh::make_teapot(n);
  }
  if (scene.rfind("torus:", 0) == 0) {
    int nu = 0, nv = 0;
    xh::parse_torus_size(scene.substr(6), nu, nv);
    return xh::make_torus(nu, nv);
  }
  const auto dot = scene.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : scene.substr(dot);
  if (ext != ".gltf" && ext != ".glb") {
    throw xh::Error("--scene '" + scene + "': expected teapot, teapot:N, torus:NUxNV or a .gltf/.glb file");
  }
  const xh::GltfScene g = xh::load_gltf(scene);
  for (const std::string& w : g.warnings) std::fprintf(stderr, "crosshatch: warning: %s: %s\n", scene.c_str(), w.c_str());
  xh::Mesh m = g.merged();
  if (m.indices.empty()) throw xh::Error(scene + ": the scene has no triangles to draw");
  if (m.normals.empty()) xh::generate_smooth_normals(m);
  return m;
}

// A camera that frames the mesh's bounding sphere from above and to the front-right.
xh::Camera frame(const xh::Mesh& m, float aspect) {
  glm::vec3 lo(m.positions[0]), hi(m.positions[0]);
  for (const glm::vec3& p : m.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::vec3 c = (lo + hi) * 0.5f;
  const float r = std::max(glm::length(hi - lo) * 0.5f, 1e-6f);
  xh::Camera cam;
  const float half = glm::radians(cam.fov_y_degrees) * 0.5f;
  const float fit = std::min(std::sin(half), std::sin(half) * aspect);
  const float d = r / fit * 1.02f;
  const glm::vec3 dir = glm::normalize(glm::vec3(0.55f, 0.45f, 1.0f));
  cam.target = c;
  cam.eye = c + dir * d;
  cam.near_plane = std::max(d - r * 1.5f, d * 0.01f);
  cam.far_plane = d + r * 1.5f;
  return cam;
}

int render(const RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  if (!(o.line_width > 0.0f && o.line_width <= xh::kMaxLineWidth)) {
    throw xh::Error("--line-width " + std::to_string(o.line_width) + " is outside (0, 255]");
  }
  const bool torus = o.scene.rfind("torus:", 0) == 0;
  const xh::Mesh mesh = load_scene(o.scene);

  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  else if (o.path != "simd") throw xh::Error("--path '" + o.path + "': expected simd or scalar");

  xh::Texture color(xh::Format::rgba8, w, h), depth(xh::Format::depth32f, w, h);
  renderer.clear(color, glm::vec4(1.0f));
  renderer.clear_depth(depth, 1.0f);
  xh::Framebuffer fb;
  fb.color[0] = &color;
  fb.depth = &depth;

  // The benchmark torus keeps the benchmark's camera and model matrix (issue 10).
  const float aspect = float(w) / float(h);
  const xh::Camera camera = torus ? xh::Camera{} : frame(mesh, aspect);
  const glm::mat4 model = torus ? glm::rotate(glm::mat4(1.0f), 0.35f, glm::vec3(1, 0, 0)) : glm::mat4(1.0f);
  const xh::Transforms tf = xh::make_transforms(camera, model, aspect);
  xh::Diffuse program;
  program.set_transforms(tf);

  std::vector<xh::SurfaceAttribs<float>> verts(mesh.positions.size());
  for (size_t i = 0; i < verts.size(); ++i) {
    verts[i].position = xh::tvec3<float>(mesh.positions[i]);
    verts[i].normal = xh::tvec3<float>(mesh.normals[i]);
  }
  xh::DrawState state;
  state.viewport = {0, 0, w, h};
  state.depth_test = true;
  // Open meshes (the teapot's rims) show their inside: cull only the closed torus.
  state.cull = torus ? xh::CullFace::back : xh::CullFace::none;
  if (o.outlines) {
    // Lines get no polygon offset in GL: push the filled pass back instead.
    state.polygon_offset = true;
    const glm::vec2 off = xh::Outline::filled_pass_offset(o.line_width);
    state.offset_factor = off.x;
    state.offset_units = off.y;
  }
  const xh::IndexBuffer ib{xh::IndexType::u32, mesh.indices.data(), mesh.indices.size()};
  renderer.draw_elements(state, fb, program, std::span<const xh::SurfaceAttribs<float>>(verts),
                         xh::Topology::triangles, ib);
  uint64_t fragments = renderer.last_draw().fragments, lines = 0;
  if (o.outlines) {
    std::vector<uint32_t> adj;
    xh::build_adjacency(mesh.indices, mesh.positions, adj);
    xh::Outline outline;
    outline.set_transforms(tf);
    xh::DrawState ls;
    ls.viewport = state.viewport;
    ls.depth_test = true;
    ls.depth_func = xh::CompareFunc::lequal;
    ls.depth_write = false;
    ls.line_width = o.line_width;
    const xh::IndexBuffer aib{xh::IndexType::u32, adj.data(), adj.size()};
    renderer.draw_elements(ls, fb, outline, std::span<const xh::SurfaceAttribs<float>>(verts),
                           xh::Topology::triangles_adjacency, aib);
    fragments += renderer.last_draw().fragments;
    lines = renderer.last_draw().primitives_out;
  }
  xh::write_ppm(color, o.output);
  std::printf("crosshatch: %s %dx%d, %zu triangles, %llu lines, %llu fragments, %d threads, %s path -> %s\n",
              o.scene.c_str(), w, h, mesh.triangle_count(), static_cast<unsigned long long>(lines),
              static_cast<unsigned long long>(fragments), renderer.threads(), o.path.c_str(), o.output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Crosshatch: a deterministic CPU reference renderer for NPR filters"};
  app.require_subcommand(1);
  RenderOptions ro;
  CLI::App* render_cmd = app.add_subcommand("render", "render a scene to an image");
  render_cmd->add_option("--scene", ro.scene, "teapot, teapot:N (subdivisions), torus:NUxNV, or a .gltf/.glb file")
      ->capture_default_str();
  render_cmd->add_flag("--outlines", ro.outlines, "draw silhouette and border edges (geometry stage)");
  render_cmd->add_option("--line-width", ro.line_width, "outline width in pixels")->capture_default_str();
  render_cmd->add_option("--size", ro.size, "image size WxH")->capture_default_str();
  render_cmd->add_option("--threads", ro.threads, "worker threads (0 = all hardware threads)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  render_cmd->add_option("--path", ro.path, "shading path: simd (fast) or scalar (reference)")
      ->capture_default_str();
  render_cmd->add_option("-o,--output", ro.output, "output file (.ppm)")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "crosshatch: %s (see crosshatch --help)\n", e.what());
    return 2;
  }
  try {
    if (render_cmd->parsed()) return render(ro);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crosshatch: %s\n", e.what());
    return 1;
  }
  return 0;
}
