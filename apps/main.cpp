// crosshatch: the command-line front end.
//
//   crosshatch render [--scene torus:NUxNV] [--size WxH] [--threads N] [--path simd|scalar]
//                     [-o FILE.ppm]
//
// Errors (bad options, bad values, failed writes) print one line, "crosshatch: what",
// and exit with status 2 (usage) or 1 (everything else); no partial output is left.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "io/ppm.h"
#include "io/torus.h"
#include "npr/camera.h"
#include "npr/diffuse.h"
#include "rasterizer/renderer.h"

namespace {

struct RenderOptions {
  std::string scene = "torus:60x50";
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

int render(const RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  if (o.scene.rfind("torus:", 0) != 0) {
    throw xh::Error("--scene '" + o.scene + "': expected torus:NUxNV (e.g. torus:60x50)");
  }
  int nu = 0, nv = 0;
  xh::parse_torus_size(o.scene.substr(6), nu, nv);
  const xh::Mesh mesh = xh::make_torus(nu, nv);

  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  else if (o.path != "simd") throw xh::Error("--path '" + o.path + "': expected simd or scalar");

  xh::Texture color(xh::Format::rgba8, w, h), depth(xh::Format::depth32f, w, h);
  renderer.clear(color, glm::vec4(1.0f));
  renderer.clear_depth(depth, 1.0f);
  xh::Framebuffer fb;
  fb.color[0] = &color;
  fb.depth = &depth;

  xh::Diffuse program;
  const glm::mat4 model = glm::rotate(glm::mat4(1.0f), 0.35f, glm::vec3(1, 0, 0));
  program.set_transforms(xh::make_transforms(xh::Camera{}, model, float(w) / float(h)));

  std::vector<xh::Diffuse::Attribs<float>> verts(mesh.positions.size());
  for (size_t i = 0; i < verts.size(); ++i) {
    verts[i].position = xh::tvec3<float>(mesh.positions[i]);
    verts[i].normal = xh::tvec3<float>(mesh.normals[i]);
  }
  xh::DrawState state;
  state.viewport = {0, 0, w, h};
  state.depth_test = true;
  state.cull = xh::CullFace::back;
  const xh::IndexBuffer ib{xh::IndexType::u32, mesh.indices.data(), mesh.indices.size()};
  renderer.draw_elements(state, fb, program, std::span<const xh::Diffuse::Attribs<float>>(verts),
                         xh::Topology::triangles, ib);
  xh::write_ppm(color, o.output);
  const auto& s = renderer.last_draw();
  std::printf("crosshatch: %s %dx%d, %zu triangles, %llu fragments, %d threads, %s path -> %s\n",
              o.scene.c_str(), w, h, mesh.triangle_count(),
              static_cast<unsigned long long>(s.fragments), renderer.threads(), o.path.c_str(),
              o.output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Crosshatch: a deterministic CPU reference renderer for NPR filters"};
  app.require_subcommand(1);
  RenderOptions ro;
  CLI::App* render_cmd = app.add_subcommand("render", "render a scene to an image");
  render_cmd->add_option("--scene", ro.scene, "built-in scene: torus:NUxNV")->capture_default_str();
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
