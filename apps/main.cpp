// crosshatch: the command-line front end.
//
//   crosshatch render [SCENE] [--filter NAME[+NAME...]] [--set FILTER.NAME=VALUE ...]
//                     [--size WxH] [--threads N] [--path simd|scalar]
//                     [--azimuth DEG] [--elevation DEG] [--distance RADII] [--fov DEG]
//                     [--light X,Y,Z] [--background R,G,B] [--no-model-colors] [--all]
//                     [-o FILE|DIR]
//
// SCENE: teapot (default), teapot:N, torus:NUxNV, or a .gltf/.glb file. The output's
// extension picks its format (.png, .exr, .ppm, ...). With --all, -o names a folder that
// gets one image per filter and contact_sheet.png.
//
// Errors (bad options, bad values, failed writes) print one line, "crosshatch: what",
// and exit with status 2 (usage) or 1 (everything else); no partial output is left.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <string>

#include "io/gltf.h"
#include "io/image.h"
#include "io/teapot.h"
#include "io/torus.h"
#include "npr/frame.h"
#include "rasterizer/renderer.h"

namespace {

struct RenderOptions {
  std::string scene = "teapot";
  std::string scene_option;
  std::string filter = "diffuse";
  std::vector<std::string> sets;
  bool outlines = false;
  float line_width = 0.0f;
  bool line_width_given = false;
  std::string size = "1280x720";
  int threads = 0;
  std::string path = "simd";
  float azimuth = 30.0f, elevation = 25.0f, distance = 0.0f, fov = 40.0f;
  std::string light = "-0.4,-1,-0.6";
  std::string background = "1,1,1";
  bool all = false;
  bool no_model_colors = false;
  std::string output = "crosshatch.png";
};

// "x,y,z" with each component in [lo, hi].
glm::vec3 parse_vec3(const std::string& option, const std::string& s, float lo, float hi) {
  float v[3];
  char extra = 0;
  if (std::sscanf(s.c_str(), "%f,%f,%f%c", &v[0], &v[1], &v[2], &extra) != 3 || !std::isfinite(v[0]) ||
      !std::isfinite(v[1]) || !std::isfinite(v[2]) || v[0] < lo || v[0] > hi || v[1] < lo || v[1] > hi ||
      v[2] < lo || v[2] > hi) {
    char range[64];
    std::snprintf(range, sizeof(range), "[%g, %g]", double(lo), double(hi));
    throw xh::Error(option + " '" + s + "': expected X,Y,Z with each in " + range);
  }
  return glm::vec3(v[0], v[1], v[2]);
}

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

// Every filter with its parameters, defaults and ranges (render --help).
std::string filters_help() {
  xh::FilterChain c;
  std::string out = "Filters (combine with +, e.g. toon+outlines; one surface filter per chain):\n";
  std::string current;
  for (const xh::FilterChain::NamedParam& p : c.params()) {
    if (p.filter != current) {
      current = p.filter;
      out += "  " + current + "\n";
    }
    std::string help = p.ref.help;
    if (p.ref.type == xh::ParamType::choice) help = help.substr(help.find(':') + 2);
    out += "    --set " + current + "." + p.ref.name + "=" + xh::param_value(p.ref) + "   " +
           xh::param_range(p.ref) + "; " + help + "\n";
  }
  return out;
}

int render(RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  if (!o.scene_option.empty()) o.scene = o.scene_option;
  if (o.path != "simd" && o.path != "scalar") throw xh::Error("--path '" + o.path + "': expected simd or scalar");
  if (!(o.fov > 1.0f && o.fov < 179.0f)) throw xh::Error("--fov " + std::to_string(o.fov) + " is outside (1, 179) degrees");
  if (!(o.distance >= 0.0f && o.distance <= 1000.0f)) throw xh::Error("--distance " + std::to_string(o.distance) + " is outside [0, 1000] radii");
  if (!(std::abs(o.elevation) <= 90.0f) || !std::isfinite(o.azimuth)) throw xh::Error("--elevation must be in [-90, 90] and --azimuth finite");

  // Every choice is checked before anything is rendered or written.
  std::vector<xh::FilterChain> chains;
  std::vector<std::string> names;
  if (o.all) {
    for (const std::string& f : xh::filter_names()) names.push_back(f == "outlines" || f == "sobel" || f == "pixelation" ? "diffuse+" + f : f);
    names.push_back("toon+outlines");
    names.push_back("gooch+sobel");
    names.push_back("hatching+outlines");
  } else {
    names.push_back(o.filter + (o.outlines ? "+outlines" : ""));
  }
  const glm::vec3 light = parse_vec3("--light", o.light, -1e6f, 1e6f);
  if (glm::length(light) == 0.0f) throw xh::Error("--light '" + o.light + "': the direction must not be zero");
  const glm::vec3 background = parse_vec3("--background", o.background, 0.0f, 1.0f);
  for (const std::string& n : names) {
    xh::FilterChain c = xh::FilterChain::parse(n);
    for (const std::string& a : o.sets) c.set(a);
    if (o.line_width_given) c.set("outlines.line_width=" + std::to_string(o.line_width));
    c.l_dir = glm::vec4(light, 0.0f);
    c.background = background;
    c.model_colors = !o.no_model_colors;
    chains.push_back(c);
  }
  if (o.all) {
    std::filesystem::create_directories(o.output);
  } else if (!xh::image_extension_supported(o.output)) {
    throw xh::Error("-o '" + o.output + "': unknown image extension (use .png, .exr, .tif, .jpg or .ppm)");
  }

  const bool torus = o.scene.rfind("torus:", 0) == 0;
  const xh::Mesh mesh = load_scene(o.scene);
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);

  xh::FrameScene scene;
  scene.mesh = &mesh;
  // The benchmark torus keeps the benchmark's camera and model matrix (issue 10).
  const float aspect = float(w) / float(h);
  scene.camera = torus ? xh::Camera{} : xh::orbit_camera(mesh, aspect, o.azimuth, o.elevation, o.distance, o.fov);
  scene.model = torus ? glm::rotate(glm::mat4(1.0f), 0.35f, glm::vec3(1, 0, 0)) : glm::mat4(1.0f);
  scene.cull_back = torus;  // open meshes (the teapot's rims) show their inside

  std::vector<xh::Texture> images;
  xh::FrameCache cache;  // targets reused from one chain to the next
  for (xh::FilterChain& c : chains) {
    xh::FrameStats st;
    images.push_back(xh::render_frame(renderer, scene, c, w, h, &st, &cache));
    const std::string out = o.all ? (std::filesystem::path(o.output) / (c.name() + ".png")).string() : o.output;
    xh::write_image(images.back(), out);
    std::printf("crosshatch: %s %dx%d, %s, %zu triangles, %llu lines, %llu fragments, %d passes, %d threads, %s path -> %s\n",
                o.scene.c_str(), w, h, c.name().c_str(), mesh.triangle_count(), static_cast<unsigned long long>(st.lines),
                static_cast<unsigned long long>(st.fragments), st.passes, renderer.threads(), o.path.c_str(), out.c_str());
  }
  if (o.all) {
    std::vector<std::pair<std::string, const xh::Texture*>> sheet;
    for (size_t i = 0; i < chains.size(); ++i) sheet.emplace_back(chains[i].name(), &images[i]);
    const std::string out = (std::filesystem::path(o.output) / "contact_sheet.png").string();
    xh::write_contact_sheet(sheet, out);
    std::printf("crosshatch: contact sheet of %zu filters -> %s\n", sheet.size(), out.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Crosshatch: a deterministic CPU reference renderer for NPR filters"};
  app.require_subcommand(1);
  RenderOptions ro;
  CLI::App* render_cmd = app.add_subcommand("render", "render a scene with a chain of filters");
  render_cmd->add_option("scene", ro.scene, "teapot (default), teapot:N (subdivisions), torus:NUxNV, or a .gltf/.glb file");
  render_cmd->add_option("--scene", ro.scene_option, "the same as SCENE");
  render_cmd->add_option("--filter", ro.filter, "filters joined by + (see the list below)")->capture_default_str();
  render_cmd->add_option("--set", ro.sets, "FILTER.NAME=VALUE: set a filter parameter (repeatable)");
  render_cmd->add_flag("--outlines", ro.outlines, "add the outlines filter to the chain");
  CLI::Option* line_width = render_cmd->add_option("--line-width", ro.line_width, "the same as --set outlines.line_width=PX");
  render_cmd->add_option("--size", ro.size, "image size WxH")->capture_default_str();
  render_cmd->add_option("--threads", ro.threads, "worker threads (0 = all hardware threads)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  render_cmd->add_option("--path", ro.path, "shading path: simd (fast) or scalar (reference)")->capture_default_str();
  render_cmd->add_option("--azimuth", ro.azimuth, "camera azimuth around the scene, degrees")->capture_default_str();
  render_cmd->add_option("--elevation", ro.elevation, "camera elevation, degrees in [-90, 90]")->capture_default_str();
  render_cmd->add_option("--distance", ro.distance, "camera distance in scene radii (0: fit the view)")->capture_default_str();
  render_cmd->add_option("--fov", ro.fov, "vertical field of view, degrees")->capture_default_str();
  render_cmd->add_option("--light", ro.light, "light direction X,Y,Z in world space (the seed's l_dir)")->capture_default_str();
  render_cmd->add_option("--background", ro.background, "background colour R,G,B in [0, 1]")->capture_default_str();
  render_cmd->add_flag("--no-model-colors", ro.no_model_colors,
                       "ignore the model's colours (glTF base colour, COLOR_0): use the filter's colour parameter");
  render_cmd->add_flag("--all", ro.all, "render every filter into the folder -o names, plus contact_sheet.png");
  render_cmd->add_option("-o,--output", ro.output, "output image (.png, .exr, .ppm, ...), or folder with --all")
      ->capture_default_str();
  render_cmd->footer(filters_help());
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
    ro.line_width_given = line_width->count() > 0;
    if (render_cmd->parsed()) return render(ro);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crosshatch: %s\n", e.what());
    return 1;
  }
  return 0;
}
