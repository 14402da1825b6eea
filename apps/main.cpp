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
//   crosshatch info SCENE [--gltf-scene N|NAME]
//   crosshatch stages [SCENE] [--filter NAME] [-o DIR]   (every stage's output, index.html)
//   crosshatch render ... --probe X,Y                    (one pixel's provenance)
//
// Exit status: 0 done; 1 a bad scene, value or failed write (one line, "crosshatch:
// what", on stderr; no partial output is left); 2 a bad command line (unknown option,
// missing argument).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>
#include <unistd.h>
#include <string>

#include "io/gltf.h"
#include "io/image.h"
#include "io/teapot.h"
#include "io/text.h"
#include "io/torus.h"
#include "npr/compare.h"
#include "npr/frame.h"
#include "npr/stages.h"
#include "npr/verify.h"
#if CROSSHATCH_HAS_GL
#include "npr/gl/gl_frame.h"
#endif
#include "rasterizer/renderer.h"

namespace {

// Half the machine's memory, in MiB (at least 1 GiB).
uint64_t default_max_memory_mib() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  const uint64_t total = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : uint64_t(8) << 30;
  return std::max<uint64_t>(total / 2 >> 20, 1024);
}

struct RenderOptions {
  std::string scene = "teapot";
  std::string scene_option;
  // Resource limits, checked before anything large is allocated.
  uint64_t max_triangles = uint64_t(1) << 26;
  uint64_t max_memory_mib = default_max_memory_mib();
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
  std::string camera = "auto";
  std::string gltf_scene;
  std::string normals = "auto";
  float crease_angle = 60.0f;
  bool orbit_given = false;
  std::string output = "crosshatch.png";
  bool stats = false;              // render --stats
  std::string stats_json;          // render --stats-json FILE
  std::string backend = "cpu";     // cpu | gl
  std::string gl_device = "auto";  // auto | software
  std::string gl_heap = "pinned";  // bench: pinned | default (glibc's malloc thresholds for llvmpipe)
  std::string probe;               // render --probe X,Y
};

#if CROSSHATCH_HAS_GL
std::unique_ptr<xh::GlRenderer> make_gl(const RenderOptions& o) {
  if (o.gl_device != "auto" && o.gl_device != "software") throw xh::Error("--gl-device '" + o.gl_device + "': expected auto or software");
  xh::GlContextOptions go;
  go.software_only = o.gl_device == "software";
  go.threads = o.threads;
  return std::make_unique<xh::GlRenderer>(go);
}
#endif

// The GL path's absence, as the one line a command that needs it prints.
[[noreturn, maybe_unused]] void no_gl(const std::string& what) {
  throw xh::Error(what + ": this build has no GL path (configure with EGL and OpenGL found: see scripts/setup.sh)");
}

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

struct LoadedScene {
  xh::Mesh mesh;
  std::vector<xh::GltfCamera> cameras;  // the glTF file's, in node order
};

bool is_gltf(const std::string& scene) {
  const auto dot = scene.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : scene.substr(dot);
  return ext == ".gltf" || ext == ".glb";
}

// The scene as one mesh in world space, with the glTF file's cameras. normals: auto (the
// file's, generated with the crease angle where it has none), smooth, flat or crease
// (generated with the crease angle even where the file has normals).
LoadedScene load_scene(const std::string& scene, const std::string& gltf_scene, const std::string& normals,
                       float crease_angle, uint64_t max_triangles = uint64_t(1) << 26,
                       const std::function<void(uint64_t)>& check_triangles = {}) {
  LoadedScene out;
  // Built-in models are checked before they are built (a glTF file's by its loader).
  auto limit = [&](uint64_t triangles) {
    if (triangles > max_triangles) {
      throw xh::Error("--scene '" + scene + "': " + std::to_string(triangles) + " triangles is over --max-triangles " +
                      std::to_string(max_triangles));
    }
    if (check_triangles) check_triangles(triangles);
  };
  xh::Mesh& m = out.mesh;
  if (!gltf_scene.empty() && !is_gltf(scene)) throw xh::Error("--gltf-scene '" + gltf_scene + "' needs a .gltf/.glb scene");
  if (scene == "teapot") {
    limit(xh::teapot_triangle_count());
    m = xh::make_teapot();
  } else if (scene.rfind("teapot:", 0) == 0) {
    char extra = 0;
    int n = 0;
    if (std::sscanf(scene.c_str() + 7, "%d%c", &n, &extra) != 1) {
      throw xh::Error("--scene '" + scene + "': expected teapot:N (subdivisions per patch)");
    }
    if (n >= 1 && n <= 256) limit(xh::teapot_triangle_count(n));
    m = xh::make_teapot(n);
  } else if (scene.rfind("torus:", 0) == 0) {
    int nu = 0, nv = 0;
    xh::parse_torus_size(scene.substr(6), nu, nv);
    limit(uint64_t(nu) * uint64_t(nv) * 2);
    m = xh::make_torus(nu, nv);
  } else if (is_gltf(scene)) {
    xh::GltfOptions options;
    options.scene = gltf_scene;
    xh::GltfLimits limits;
    limits.max_triangles = max_triangles;
    const xh::GltfScene g = xh::load_gltf(scene, limits, options);
    for (const std::string& w : g.warnings) std::fprintf(stderr, "crosshatch: warning: %s: %s\n", scene.c_str(), w.c_str());
    out.cameras = g.cameras;
    m = g.merged();
  } else {
    throw xh::Error("--scene '" + scene + "': expected teapot, teapot:N, torus:NUxNV or a .gltf/.glb file");
  }
  if (m.indices.empty()) throw xh::Error(scene + ": the scene has no triangles to draw");
  if (normals == "smooth") xh::generate_normals(m, 180.0f);
  else if (normals == "flat") xh::generate_normals(m, 0.0f);
  else if (normals == "crease" || m.normals.empty()) xh::generate_normals(m, crease_angle);
  return out;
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

// The scene, camera and renderer options render and verify share: checked before anything
// is loaded.
void check_scene_options(RenderOptions& o) {
  if (!o.scene_option.empty()) o.scene = o.scene_option;
  if (o.path != "simd" && o.path != "scalar") throw xh::Error("--path '" + o.path + "': expected simd or scalar");
  if (!(o.fov > 1.0f && o.fov < 179.0f)) throw xh::Error("--fov " + std::to_string(o.fov) + " is outside (1, 179) degrees");
  if (!(o.distance >= 0.0f && o.distance <= 1000.0f)) throw xh::Error("--distance " + std::to_string(o.distance) + " is outside [0, 1000] radii");
  if (!(std::abs(o.elevation) <= 90.0f) || !std::isfinite(o.azimuth)) throw xh::Error("--elevation must be in [-90, 90] and --azimuth finite");
  if (o.normals != "auto" && o.normals != "smooth" && o.normals != "flat" && o.normals != "crease") {
    throw xh::Error("--normals '" + o.normals + "': expected auto, smooth, flat or crease");
  }
  if (!(o.crease_angle >= 0.0f && o.crease_angle <= 180.0f)) throw xh::Error("--crease-angle " + std::to_string(o.crease_angle) + " is outside [0, 180] degrees");
  if (o.camera != "auto" && o.camera != "orbit" &&
      (o.camera.empty() || o.camera.size() > 6 || o.camera.find_first_not_of("0123456789") != std::string::npos)) {
    throw xh::Error("--camera '" + o.camera + "': expected auto, orbit or a glTF camera number");
  }
}

// Refuses work estimated to need more than --max-memory, before allocating it.
void check_memory(const RenderOptions& o, uint64_t bytes, const std::string& what) {
  const uint64_t mib = (bytes + (1u << 20) - 1) >> 20;
  if (mib > o.max_memory_mib) {
    throw xh::Error(what + " needs about " + std::to_string(mib) + " MiB, over --max-memory " + std::to_string(o.max_memory_mib) +
                    " MiB");
  }
}

// The loaded scene and its camera for a w x h image.
struct SceneSetup {
  LoadedScene loaded;
  xh::FrameScene scene;
};

void setup_scene(const RenderOptions& o, int w, int h, SceneSetup& out, const std::function<void(uint64_t)>& check_triangles = {}) {
  int camera_index = -1;  // a glTF camera, or -1: orbit
  const bool orbit = o.camera == "orbit" || (o.camera == "auto" && o.orbit_given);
  if (o.camera != "auto" && o.camera != "orbit") camera_index = std::stoi(o.camera);
  const bool torus = o.scene.rfind("torus:", 0) == 0;
  out.loaded = load_scene(o.scene, o.gltf_scene, o.normals, o.crease_angle, o.max_triangles, check_triangles);
  const xh::Mesh& mesh = out.loaded.mesh;
  const std::vector<xh::GltfCamera>& cameras = out.loaded.cameras;
  if (camera_index >= int(cameras.size())) {
    throw xh::Error("--camera " + o.camera + ": the scene has " + std::to_string(cameras.size()) + " cameras");
  }
  if (o.camera == "auto" && !orbit && !cameras.empty()) camera_index = 0;
  // The benchmark torus keeps the benchmark's camera, model matrix and culling (issue 10);
  // other meshes are not culled: open ones (the teapot's rims) show their inside.
  if (torus) {
    out.scene = xh::torus_benchmark_scene(mesh);
    return;
  }
  xh::FrameScene& scene = out.scene;
  scene.mesh = &mesh;
  scene.camera = camera_index >= 0 ? xh::gltf_camera(cameras[size_t(camera_index)], mesh)
                                   : xh::orbit_camera(mesh, float(w) / float(h), o.azimuth, o.elevation, o.distance, o.fov);
}

// The memory of the largest frame of the chains (no triangles): what a command checks
// against --max-memory before anything is loaded.
uint64_t largest_frame_bytes(const std::vector<xh::FilterChain>& chains, int w, int h) {
  uint64_t bytes = 0;
  for (const xh::FilterChain& c : chains) bytes = std::max(bytes, xh::estimate_frame_bytes(c, w, h, 0));
  return bytes;
}

// The chains a command renders: --filter (with --outlines), or with --all every filter
// (post filters and outlines over diffuse) and three combinations; every --set applied.
std::vector<xh::FilterChain> build_chains(const RenderOptions& o) {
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
  return chains;
}

// One frame's counters, pass by pass (render --stats).
void print_stats(const xh::FrameStats& st) {
  auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("  %-20s %9s %9s %9s %9s %9s %9s %9s %9s %10s %10s %11s %10s %10s\n", "pass", "vertices", "prims in", "gs emits",
              "prims out", "clip away", "culled", "empty", "set up", "fragments", "helpers", "early z rej", "late z rej", "written");
  for (const xh::FrameStats::Pass& p : st.pass_stats) {
    const xh::DrawStats& d = p.draw;
    std::printf("  %-20s %9llu %9llu %9llu %9llu %9llu %9llu %9llu %9llu %10llu %10llu %11llu %10llu %10llu\n", p.name.c_str(),
                u(d.vertices_shaded), u(d.primitives_in), u(d.geometry_vertices), u(d.primitives_out), u(d.primitives_clipped_away),
                u(d.primitives_culled), u(d.primitives_empty), u(d.primitives_setup), u(d.fragments), u(d.helper_fragments),
                u(d.early_depth_rejects), u(d.late_depth_rejects), u(d.fragments_written));
  }
  std::printf("  %-20s %9s %9s %9s %9s %9s\n", "", "vertex ms", "geom ms", "setup ms", "raster ms", "discards");
  for (const xh::FrameStats::Pass& p : st.pass_stats) {
    const xh::DrawStats& d = p.draw;
    std::printf("  %-20s %9.3f %9.3f %9.3f %9.3f %9llu\n", p.name.c_str(), 1e3 * d.seconds_vertex, 1e3 * d.seconds_geometry,
                1e3 * d.seconds_setup, 1e3 * d.seconds_raster, u(d.fragments_discarded));
  }
  std::printf("  %-20s post passes %.3f ms\n", "total", 1e3 * st.seconds_post);
}

std::string stats_json_entry(const std::string& scene, const std::string& chain, int w, int h, const xh::FrameStats& st) {
  std::string out = "  {\"scene\": \"" + xh::json_escape(scene) + "\", \"filter\": \"" + chain + "\", \"width\": " + std::to_string(w) +
                    ", \"height\": " + std::to_string(h) + ", \"post_ms\": " + std::to_string(1e3 * st.seconds_post) + ", \"passes\": [";
  for (size_t i = 0; i < st.pass_stats.size(); ++i) {
    out += std::string(i ? "," : "") + "\n    " + xh::pass_stats_json(st.pass_stats[i].name, st.pass_stats[i].draw);
  }
  return out + "\n  ]}";
}

int render(RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  check_scene_options(o);
  if (o.backend != "cpu" && o.backend != "gl") throw xh::Error("--backend '" + o.backend + "': expected cpu or gl");
#if CROSSHATCH_HAS_GL
  std::unique_ptr<xh::GlRenderer> gl;
  if (o.backend == "gl") gl = make_gl(o);
#else
  if (o.backend == "gl") no_gl("--backend gl");
#endif
  if (o.backend == "gl" && (o.stats || !o.stats_json.empty())) {
    throw xh::Error("--stats and --stats-json count the CPU pipeline's stages; the GL path has no such counters");
  }
  std::vector<std::string> json_entries;

  // Every choice is checked before anything is rendered or written.
  std::vector<xh::FilterChain> chains = build_chains(o);
  // A folder of models: each is rendered into OUT/<its path in the folder>/ (with --all)
  // or OUT/<its path>.png; a bad file is reported and the rest go on.
  const bool batch = std::filesystem::is_directory(o.scene);
  // --probe X,Y: image coordinates (x right, y down from the top-left corner, as an image
  // viewer shows them); the frame is traced with the pixel in window coordinates (y up).
  int probe_x = -1, probe_y = -1;
  if (!o.probe.empty()) {
    char extra = 0;
    int px = 0, py = 0;
    if (std::sscanf(o.probe.c_str(), "%d,%d%c", &px, &py, &extra) != 2 || px < 0 || py < 0 || px >= w || py >= h) {
      throw xh::Error("--probe '" + o.probe + "': expected X,Y inside the " + std::to_string(w) + "x" + std::to_string(h) +
                      " image (0,0 is its top-left pixel)");
    }
    if (o.all || batch || o.backend != "cpu") throw xh::Error("--probe follows one pixel of one CPU frame: not with --all, a folder or --backend gl");
    probe_x = px;
    probe_y = h - 1 - py;
  }
  if (o.all || batch) {
    if (std::filesystem::exists(o.output) && !std::filesystem::is_directory(o.output)) {
      throw xh::Error("-o '" + o.output + "': " + (batch ? "a folder of scenes" : "--all") + " needs an output folder");
    }
  } else if (!xh::image_extension_supported(o.output)) {
    throw xh::Error("-o '" + o.output + "': unknown image extension (use .png, .exr, .tif, .jpg or .ppm)");
  }

  // Memory: the frames (the largest chain) and, with --all, every image kept for the sheet.
  const uint64_t frame_bytes = largest_frame_bytes(chains, w, h);
  const uint64_t kept = uint64_t(chains.size()) * 4 * uint64_t(w) * uint64_t(h);
  const std::string what = "a " + std::to_string(w) + "x" + std::to_string(h) + " frame";
  check_memory(o, frame_bytes + kept, what);
  auto fits = [&](uint64_t triangles) {
    check_memory(o, frame_bytes + kept + xh::kFrameBytesPerTriangle * triangles, what + " of " + std::to_string(triangles) + " triangles");
  };
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  xh::FrameCache cache;  // targets reused from one chain (and scene) to the next

  // One scene: every chain rendered first, then every file written (a scene that fails
  // leaves no files behind).
  auto render_scene = [&](RenderOptions& so, const std::string& output, bool quiet) {
    SceneSetup setup;
    setup_scene(so, w, h, setup, fits);
    const xh::Mesh& mesh = setup.loaded.mesh;
    fits(mesh.triangle_count());
    std::vector<xh::Texture> images;
    std::vector<xh::FrameStats> stats(chains.size());
    for (size_t i = 0; i < chains.size(); ++i) {
#if CROSSHATCH_HAS_GL
      if (gl) {
        images.push_back(gl->render_frame(setup.scene, chains[i], w, h, &stats[i]));
        continue;
      }
#endif
      if (probe_x >= 0) {
        xh::FrameTrace trace;
        trace.probe_x = probe_x;
        trace.probe_y = probe_y;
        images.push_back(xh::render_frame(renderer, setup.scene, chains[i], w, h, &stats[i], &cache, &trace));
        std::printf("%s", xh::describe_probe(trace, images.back(), probe_x, probe_y).c_str());
        continue;
      }
      images.push_back(xh::render_frame(renderer, setup.scene, chains[i], w, h, &stats[i], &cache));
    }
    if (!so.stats_json.empty()) {
      for (size_t i = 0; i < chains.size(); ++i) json_entries.push_back(stats_json_entry(so.scene, chains[i].name(), w, h, stats[i]));
    }
    // Folders only now, once there is something to put in them.
    const std::filesystem::path folder = so.all ? std::filesystem::path(output) : std::filesystem::path(output).parent_path();
    if (!folder.empty()) std::filesystem::create_directories(folder);
    for (size_t i = 0; i < chains.size(); ++i) {
      const xh::FilterChain& c = chains[i];
      const std::string out = so.all ? (std::filesystem::path(output) / (c.name() + ".png")).string() : output;
      xh::write_image(images[i], out);
      if (quiet) continue;
#if CROSSHATCH_HAS_GL
      if (gl) {
        std::printf("crosshatch: %s %dx%d, %s, %zu triangles, %d passes, GL: %s -> %s\n", so.scene.c_str(), w, h, c.name().c_str(),
                    mesh.triangle_count(), stats[i].passes, gl->context().description().c_str(), out.c_str());
        continue;
      }
#endif
      std::printf("crosshatch: %s %dx%d, %s, %zu triangles, %llu lines, %llu fragments, %d passes, %d threads, %s path -> %s\n",
                  so.scene.c_str(), w, h, c.name().c_str(), mesh.triangle_count(), static_cast<unsigned long long>(stats[i].lines),
                  static_cast<unsigned long long>(stats[i].fragments), stats[i].passes, renderer.threads(), so.path.c_str(), out.c_str());
      if (so.stats) print_stats(stats[i]);
    }
    if (so.all) {
      std::vector<std::pair<std::string, const xh::Texture*>> sheet;
      for (size_t i = 0; i < chains.size(); ++i) sheet.emplace_back(chains[i].name(), &images[i]);
      const std::string out = (std::filesystem::path(output) / "contact_sheet.png").string();
      xh::write_contact_sheet(sheet, out);
      if (!quiet) std::printf("crosshatch: contact sheet of %zu filters -> %s\n", sheet.size(), out.c_str());
    }
  };
  auto write_json = [&] {
    if (o.stats_json.empty()) return;
    std::string text = "[\n";
    for (size_t i = 0; i < json_entries.size(); ++i) text += json_entries[i] + (i + 1 < json_entries.size() ? ",\n" : "\n");
    text += "]\n";
    xh::write_text_file(o.stats_json, text, "--stats-json");
  };
  if (!batch) {
    render_scene(o, o.output, false);
    write_json();
    return 0;
  }

  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(o.scene, std::filesystem::directory_options::skip_permission_denied)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".gltf" || ext == ".glb")) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw xh::Error("'" + o.scene + "': no .gltf or .glb files in the folder");
  const bool tty = isatty(fileno(stderr)) != 0;
  std::vector<std::pair<std::string, std::string>> failed;
  for (size_t k = 0; k < files.size(); ++k) {
    const std::filesystem::path rel = std::filesystem::relative(files[k], o.scene);
    if (tty) std::fprintf(stderr, "\r\033[K[%zu/%zu] %s", k + 1, files.size(), rel.string().c_str());
    RenderOptions so = o;
    so.scene = files[k].string();
    std::filesystem::path out = std::filesystem::path(o.output) / rel;
    out.replace_extension(o.all ? "" : ".png");
    try {
      render_scene(so, out.string(), true);
      std::printf("crosshatch: %s -> %s\n", rel.string().c_str(), out.string().c_str());
    } catch (const std::exception& e) {
      failed.emplace_back(rel.string(), e.what());
      if (tty) std::fprintf(stderr, "\r\033[K");
      std::fprintf(stderr, "crosshatch: %s\n", e.what());
    }
  }
  if (tty) std::fprintf(stderr, "\r\033[K");
  write_json();
  std::printf("crosshatch: %zu of %zu scenes rendered, %zu failed\n", files.size() - failed.size(), files.size(), failed.size());
  for (const auto& [file, why] : failed) std::printf("  failed: %s: %s\n", file.c_str(), why.c_str());
  return failed.empty() ? 0 : 1;
}

// crosshatch stages: one frame traced, every stage's output and index.html (npr/stages.h).
int stages(RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  check_scene_options(o);
  std::vector<xh::FilterChain> chains = build_chains(o);
  if (std::filesystem::exists(o.output) && !std::filesystem::is_directory(o.output)) {
    throw xh::Error("-o '" + o.output + "': stages needs an output folder");
  }
  // The frame, plus the trace: six 4-byte maps per pass, copies of its targets, and the
  // stage images (about as many again).
  const uint64_t passes = 3 + chains[0].post.size() * 2;
  const uint64_t frame = largest_frame_bytes(chains, w, h) * 3 + passes * 24 * uint64_t(w) * uint64_t(h);
  check_memory(o, frame, "stages of a " + std::to_string(w) + "x" + std::to_string(h) + " frame");
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  SceneSetup setup;
  setup_scene(o, w, h, setup, [&](uint64_t triangles) {
    check_memory(o, frame + 2 * xh::kFrameBytesPerTriangle * triangles, "stages of " + std::to_string(triangles) + " triangles");
  });
  xh::StagesOptions so;
  so.scene_name = o.scene;
  const xh::StagesReport rep = xh::write_stages(renderer, setup.scene, chains[0], w, h, o.output, so);
  std::printf("crosshatch: stages of %s on %s %dx%d: %zu files -> %s\n", chains[0].name().c_str(), o.scene.c_str(), w, h,
              rep.files.size(), (std::filesystem::path(o.output) / "index.html").string().c_str());
  return 0;
}

// crosshatch info SCENE: what the loader made of a scene.
int info(const std::string& scene, const std::string& gltf_scene) {
  auto vec = [](const glm::vec3& v) {
    char b[96];
    std::snprintf(b, sizeof(b), "(%g, %g, %g)", double(v.x), double(v.y), double(v.z));
    return std::string(b);
  };
  if (!is_gltf(scene)) {
    const LoadedScene l = load_scene(scene, gltf_scene, "auto", 60.0f);
    glm::vec3 lo = l.mesh.positions[0], hi = lo;
    for (const glm::vec3& p : l.mesh.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    std::printf("%s: built-in\n  %zu triangles, %zu vertices, normals, %s\n  bounds %s to %s\n", scene.c_str(),
                l.mesh.triangle_count(), l.mesh.positions.size(), l.mesh.uvs.empty() ? "no uvs" : "uvs", vec(lo).c_str(),
                vec(hi).c_str());
    return 0;
  }
  xh::GltfOptions options;
  options.scene = gltf_scene;
  const xh::GltfScene g = xh::load_gltf(scene, {}, options);
  std::printf("%s\n", scene.c_str());
  std::printf("  scenes: %zu", g.scene_names.size());
  for (size_t i = 0; i < g.scene_names.size(); ++i) {
    std::printf("%s %zu%s%s%s", i ? "," : "", i, g.scene_names[i].empty() ? "" : (" '" + g.scene_names[i] + "'").c_str(),
                int(i) == g.scene_index ? " (loaded)" : "", "");
  }
  std::printf("\n  primitives: %zu, triangles: %zu\n", g.primitives.size(), g.triangle_count());
  for (const xh::ScenePrimitive& p : g.primitives) {
    std::printf("    mesh %d primitive %d (node %d): %zu triangles, %zu vertices, %s normals, %s, %s, material %d\n", p.mesh_index,
                p.primitive_index, p.node_index, p.mesh.triangle_count(), p.mesh.positions.size(), p.has_normals ? "file" : "generated",
                p.mesh.uvs.empty() ? "no uvs" : "uvs", p.color0.empty() ? "no COLOR_0" : "COLOR_0", p.material);
  }
  std::printf("  materials: %zu\n", g.materials.size());
  for (size_t i = 0; i < g.materials.size(); ++i) {
    const xh::GltfMaterial& m = g.materials[i];
    std::printf("    %zu '%s': base colour (%g, %g, %g, %g)", i, m.name.c_str(), double(m.base_color.r), double(m.base_color.g),
                double(m.base_color.b), double(m.base_color.a));
    if (m.texture >= 0) std::printf(", texture %d (TEXCOORD_%d)", m.texture, m.texcoord);
    std::printf("\n");
  }
  std::printf("  textures: %zu\n", g.textures.size());
  for (size_t i = 0; i < g.textures.size(); ++i) {
    const xh::GltfTexture& t = g.textures[i];
    std::printf("    %zu '%s': %dx%d, %d mip levels\n", i, t.name.c_str(), t.image->level(0).width(), t.image->level(0).height(),
                t.image->levels());
  }
  std::printf("  bounds: %s to %s\n", vec(g.bounds_min).c_str(), vec(g.bounds_max).c_str());
  std::printf("  cameras: %zu\n", g.cameras.size());
  for (size_t i = 0; i < g.cameras.size(); ++i) {
    const xh::GltfCamera& c = g.cameras[i];
    const glm::vec3 eye(c.world[3]);
    if (c.orthographic) {
      std::printf("    %zu '%s' (node %d): orthographic, xmag %g, ymag %g, znear %g, zfar %g, at %s\n", i, c.name.c_str(), c.node,
                  c.xmag, c.ymag, c.znear, c.zfar, vec(eye).c_str());
    } else {
      char zfar[32] = "infinite";
      if (c.zfar > 0.0) std::snprintf(zfar, sizeof(zfar), "%g", c.zfar);
      std::printf("    %zu '%s' (node %d): perspective, yfov %g degrees, aspect %g, znear %g, zfar %s, at %s\n", i, c.name.c_str(),
                  c.node, c.yfov * 180.0 / 3.14159265358979, c.aspect, c.znear, zfar, vec(eye).c_str());
    }
  }
  std::printf("  warnings: %zu\n", g.warnings.size());
  for (const std::string& w : g.warnings) std::printf("    %s\n", w.c_str());
  return 0;
}

// crosshatch verify: the frame's visibility and outlines against Embree ray casts.
int verify(RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  check_scene_options(o);
  xh::FilterChain c = xh::FilterChain::parse("diffuse+outlines");
  for (const std::string& a : o.sets) {
    if (a.rfind("outlines.", 0) != 0) throw xh::Error("--set '" + a + "': verify takes only outlines parameters");
    c.set(a);
  }
  if (o.line_width_given) c.set("outlines.line_width=" + std::to_string(o.line_width));
  // The frame, both id and depth buffers, two images; Embree's BVH per triangle.
  constexpr uint64_t kVerifyBytesPerPixel = 48, kVerifyBytesPerTriangle = 400;
  check_memory(o, kVerifyBytesPerPixel * uint64_t(w) * uint64_t(h), "verify at " + std::to_string(w) + "x" + std::to_string(h));
  std::filesystem::create_directories(o.output);
  SceneSetup setup;
  setup_scene(o, w, h, setup);
  check_memory(o, kVerifyBytesPerPixel * uint64_t(w) * uint64_t(h) + kVerifyBytesPerTriangle * setup.loaded.mesh.triangle_count(),
               "verify of " + std::to_string(setup.loaded.mesh.triangle_count()) + " triangles");
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  const xh::VerifyReport rep = xh::verify_frame(renderer, setup.scene, w, h, c.outline);
  const std::string vis = (std::filesystem::path(o.output) / "visibility.png").string();
  const std::string lines = (std::filesystem::path(o.output) / "outlines.png").string();
  xh::write_image(rep.visibility.image, vis);
  xh::write_image(rep.outlines.image, lines);
  std::printf("crosshatch verify: %s %dx%d, %zu triangles, %d threads\n", o.scene.c_str(), w, h,
              setup.loaded.mesh.triangle_count(), renderer.threads());
  std::printf("  visibility: %s\n    -> %s (grey: agree, yellow: edge tie, blue: depth tie, red: error)\n",
              rep.visibility.summary().c_str(), vis.c_str());
  std::printf("  outlines: %s\n    -> %s (black: line, red: false, magenta: stray, green: missing)\n",
              rep.outlines.summary().c_str(), lines.c_str());
  if (!rep.ok()) {
    std::fprintf(stderr, "crosshatch: verify: %llu pixels where the rasterizer and the ray casts disagree (see %s)\n",
                 static_cast<unsigned long long>(rep.visibility.errors), vis.c_str());
    return 1;
  }
  return 0;
}

// crosshatch compare: every chain on the CPU pipeline and on the GL path, side by side.
int compare(RenderOptions& o) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  check_scene_options(o);
  std::vector<xh::FilterChain> chains = build_chains(o);
#if CROSSHATCH_HAS_GL
  if (std::filesystem::exists(o.output) && !std::filesystem::is_directory(o.output)) {
    throw xh::Error("-o '" + o.output + "': compare writes a folder of images");
  }
  const uint64_t frame_bytes = largest_frame_bytes(chains, w, h);
  check_memory(o, 2 * frame_bytes + 12 * uint64_t(w) * uint64_t(h), "compare at " + std::to_string(w) + "x" + std::to_string(h));
  std::unique_ptr<xh::GlRenderer> gl = make_gl(o);
  SceneSetup setup;
  setup_scene(o, w, h, setup);
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  xh::FrameCache cache;
  struct Row {
    std::string name;
    xh::Texture cpu, gl;
    xh::ImageDiff diff;
    xh::GlTolerance tol;
    bool ok;
  };
  std::vector<Row> rows;
  for (xh::FilterChain& c : chains) {
    Row r;
    r.name = c.name();
    r.cpu = xh::render_frame(renderer, setup.scene, c, w, h, nullptr, &cache);
    r.gl = gl->render_frame(setup.scene, c, w, h);
    r.diff = xh::diff_images(r.cpu, r.gl);
    r.tol = xh::gl_tolerance(r.name);
    r.ok = r.tol.accepts(r.diff);
    rows.push_back(std::move(r));
  }
  std::filesystem::create_directories(o.output);
  for (const Row& r : rows) {
    const std::filesystem::path base = std::filesystem::path(o.output) / r.name;
    xh::write_image(r.cpu, base.string() + ".cpu.png");
    xh::write_image(r.gl, base.string() + ".gl.png");
    xh::write_image(r.diff.image, base.string() + ".diff.png");
  }
  std::printf("crosshatch compare: %s %dx%d, %zu triangles; CPU %d threads against GL: %s\n", o.scene.c_str(), w, h,
              setup.loaded.mesh.triangle_count(), renderer.threads(), gl->context().description().c_str());
  int failed = 0;
  for (const Row& r : rows) {
    std::printf("  %-22s %s  [%s: PSNR >= %.0f dB, <= %.2f%% over 1/255]\n", r.name.c_str(), r.diff.summary().c_str(),
                r.ok ? "ok" : "OUTSIDE", r.tol.min_psnr, 100.0 * r.tol.max_over_one);
    failed += r.ok ? 0 : 1;
  }
  std::printf("  images: %s/NAME.{cpu,gl,diff}.png (diff: grey agree, blue 1/255, red more)\n", o.output.c_str());
  if (failed) {
    std::fprintf(stderr, "crosshatch: compare: %d of %zu filters outside their tolerance (npr/compare.cpp)\n", failed, rows.size());
    return 1;
  }
  return 0;
#else
  (void)chains;
  no_gl("compare");
#endif
}

// The machine a benchmark ran on: "AMD EPYC, 2 hardware threads".
std::string machine_line() {
  std::string model = "unknown CPU";
  if (std::FILE* f = std::fopen("/proc/cpuinfo", "r")) {
    char line[512];
    while (std::fgets(line, sizeof(line), f)) {
      if (std::strncmp(line, "model name", 10) == 0) {
        const char* c = std::strchr(line, ':');
        if (c) model = std::string(c + 2, std::strcspn(c + 2, "\n"));
        break;
      }
    }
    std::fclose(f);
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

struct Timing {
  std::vector<double> ms;
  double median() const {
    std::vector<double> v = ms;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  }
  double min() const { return ms.empty() ? 0.0 : *std::min_element(ms.begin(), ms.end()); }
  double max() const { return ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end()); }
};

// crosshatch bench: frame times per filter and backend, after a warm-up frame.
int bench(RenderOptions& o, int frames, bool json) {
  int w = 0, h = 0;
  parse_size(o.size, w, h);
  check_scene_options(o);
  if (frames < 1 || frames > 100000) throw xh::Error("--frames " + std::to_string(frames) + " is outside 1..100000");
  if (o.backend != "cpu" && o.backend != "gl" && o.backend != "both") throw xh::Error("--backend '" + o.backend + "': expected cpu, gl or both");
  if (o.gl_heap != "pinned" && o.gl_heap != "default") throw xh::Error("--gl-heap '" + o.gl_heap + "': expected pinned or default");
  const bool cpu = o.backend != "gl", use_gl = o.backend != "cpu";
#if CROSSHATCH_HAS_GL
  std::unique_ptr<xh::GlRenderer> gl;
  if (use_gl) {
    // Before the context: llvmpipe at its best in every run (context.h). `default` leaves
    // glibc's thresholds alone, as an application that never calls mallopt has them: how
    // fast llvmpipe is there (on a 2-core VM, up to 2.1x slower on the 100k torus at 1080p).
    if (o.gl_heap == "pinned") xh::steady_heap_for_benchmark();
    gl = make_gl(o);
  }
#else
  if (use_gl) no_gl("bench --backend " + o.backend);
#endif
  std::vector<xh::FilterChain> chains = build_chains(o);
  const uint64_t frame_bytes = largest_frame_bytes(chains, w, h);
  SceneSetup setup;
  setup_scene(o, w, h, setup, [&](uint64_t t) { check_memory(o, frame_bytes + xh::kFrameBytesPerTriangle * t, "bench"); });
  xh::Renderer renderer(o.threads);
  if (o.path == "scalar") renderer.set_shading_path(xh::ShadingPath::scalar);
  xh::FrameCache cache;
  xh::FrameCache gl_cache;  // the GL path's read-back image, kept as the CPU path's is
  struct Row {
    std::string name;
    Timing cpu, gl;
    xh::FrameStats stages;  // CPU, summed over the timed frames
  };
  std::vector<Row> rows;
  using clock = std::chrono::steady_clock;
  for (xh::FilterChain& c : chains) {
    Row row;
    row.name = c.name();
    for (int f = -1; f < frames; ++f) {  // frame -1: the warm-up (programs, pools, tonal art map)
      if (cpu) {
        xh::FrameStats st;
        const auto t0 = clock::now();
        xh::Texture image = xh::render_frame(renderer, setup.scene, c, w, h, &st, &cache);
        const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
        cache.recycle(std::move(image));
        if (f >= 0) {
          row.cpu.ms.push_back(ms);
          row.stages.seconds_vertex += st.seconds_vertex;
          row.stages.seconds_geometry += st.seconds_geometry;
          row.stages.seconds_setup += st.seconds_setup;
          row.stages.seconds_raster += st.seconds_raster;
          row.stages.seconds_post += st.seconds_post;
        }
      }
#if CROSSHATCH_HAS_GL
      if (gl) {
        const auto t0 = clock::now();
        xh::Texture image = gl->render_frame(setup.scene, c, w, h, nullptr, &gl_cache);
        const double ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
        gl_cache.recycle(std::move(image));
        if (f >= 0) row.gl.ms.push_back(ms);
      }
#endif
    }
    rows.push_back(std::move(row));
  }
  std::string gl_name;
#if CROSSHATCH_HAS_GL
  if (gl) gl_name = gl->context().description();
#endif
  const char* isa = renderer.isa() == xh::Isa::avx512 ? "avx512" : "generic (SSE2)";
  auto per_frame = [&](double s) { return 1e3 * s / frames; };
  if (json) {
    std::printf("{\n  \"scene\": \"%s\", \"width\": %d, \"height\": %d, \"triangles\": %zu, \"frames\": %d,\n", xh::json_escape(o.scene).c_str(), w,
                h, setup.loaded.mesh.triangle_count(), frames);
    std::printf("  \"machine\": \"%s\", \"simd\": \"%s\", \"threads\": %d, \"gl\": \"%s\",",
                xh::json_escape(machine_line()).c_str(), isa, renderer.threads(), xh::json_escape(gl_name).c_str());
    if (use_gl) std::printf(" \"gl_heap\": \"%s\",", o.gl_heap.c_str());
    std::printf("\n  \"filters\": [\n");
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      std::printf("    {\"filter\": \"%s\"", r.name.c_str());
      if (cpu) {
        std::printf(", \"cpu_ms\": {\"median\": %.4f, \"min\": %.4f, \"max\": %.4f}", r.cpu.median(), r.cpu.min(), r.cpu.max());
        std::printf(", \"cpu_stages_ms\": {\"vertex\": %.4f, \"geometry\": %.4f, \"setup\": %.4f, \"raster\": %.4f, \"post\": %.4f}",
                    per_frame(r.stages.seconds_vertex), per_frame(r.stages.seconds_geometry), per_frame(r.stages.seconds_setup),
                    per_frame(r.stages.seconds_raster), per_frame(r.stages.seconds_post));
      }
      if (use_gl) std::printf(", \"gl_ms\": {\"median\": %.4f, \"min\": %.4f, \"max\": %.4f}", r.gl.median(), r.gl.min(), r.gl.max());
      if (cpu && use_gl) std::printf(", \"gl_over_cpu\": %.4f", r.gl.median() / r.cpu.median());
      std::printf("}%s\n", i + 1 < rows.size() ? "," : "");
    }
    std::printf("  ]\n}\n");
    return 0;
  }
  std::printf("crosshatch bench: %s %dx%d, %zu triangles, %d frames after one warm-up, median (min-max) ms\n", o.scene.c_str(), w, h,
              setup.loaded.mesh.triangle_count(), frames);
  const std::string gl_line = use_gl ? "; GL: " + gl_name + ", heap " + o.gl_heap : "";
  std::printf("  machine: %s; CPU pipeline %d threads, %s%s\n", machine_line().c_str(), renderer.threads(), isa,
              gl_line.c_str());
  for (const Row& r : rows) {
    std::printf("  %-24s", r.name.c_str());
    if (cpu) std::printf(" cpu %8.2f (%.2f-%.2f)", r.cpu.median(), r.cpu.min(), r.cpu.max());
    if (use_gl) std::printf("  gl %8.2f (%.2f-%.2f)", r.gl.median(), r.gl.min(), r.gl.max());
    if (cpu && use_gl) std::printf("  gl/cpu %.2fx", r.gl.median() / r.cpu.median());
    if (cpu) {
      std::printf("  [vertex %.2f, geometry %.2f, setup %.2f, raster %.2f, post %.2f]", per_frame(r.stages.seconds_vertex),
                  per_frame(r.stages.seconds_geometry), per_frame(r.stages.seconds_setup), per_frame(r.stages.seconds_raster),
                  per_frame(r.stages.seconds_post));
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

// The scene, camera and renderer options of render and verify.
struct SceneOptionHandles {
  std::vector<CLI::Option*> orbit;
  CLI::Option* line_width = nullptr;
};

SceneOptionHandles add_scene_options(CLI::App* cmd, RenderOptions& ro) {
  SceneOptionHandles h;
  cmd->add_option("scene", ro.scene, "teapot (default), teapot:N (subdivisions), torus:NUxNV, or a .gltf/.glb file");
  cmd->add_option("--scene", ro.scene_option, "the same as SCENE");
  cmd->add_option("--size", ro.size, "image size WxH")->capture_default_str();
  cmd->add_option("--threads", ro.threads, "worker threads (0 = all hardware threads)")->check(CLI::Range(0, 256))->capture_default_str();
  cmd->add_option("--path", ro.path, "shading path: simd (fast) or scalar (reference)")->capture_default_str();
  cmd->add_option("--camera", ro.camera,
                  "auto (the glTF file's first camera if it has one and no orbit option is given, else orbit), "
                  "orbit, or N (the file's camera N, see crosshatch info)")
      ->capture_default_str();
  h.orbit = {cmd->add_option("--azimuth", ro.azimuth, "orbit camera azimuth around the scene, degrees")->capture_default_str(),
             cmd->add_option("--elevation", ro.elevation, "orbit camera elevation, degrees in [-90, 90]")->capture_default_str(),
             cmd->add_option("--distance", ro.distance, "orbit camera distance in scene radii (0: fit the view)")->capture_default_str(),
             cmd->add_option("--fov", ro.fov, "orbit camera vertical field of view, degrees")->capture_default_str()};
  cmd->add_option("--gltf-scene", ro.gltf_scene, "the glTF scene to draw: its number or name (default: the file's default scene)");
  cmd->add_option("--normals", ro.normals,
                  "auto (the file's; generated where it has none), smooth, flat, or crease (generated with --crease-angle)")
      ->capture_default_str();
  cmd->add_option("--crease-angle", ro.crease_angle, "generated normals: faces further apart than this keep a hard edge, degrees")
      ->capture_default_str();
  cmd->add_option("--set", ro.sets, "FILTER.NAME=VALUE: set a filter parameter (repeatable)");
  h.line_width = cmd->add_option("--line-width", ro.line_width, "the same as --set outlines.line_width=PX");
  cmd->add_option("--max-triangles", ro.max_triangles, "refuse scenes with more triangles")->capture_default_str();
  cmd->add_option("--max-memory", ro.max_memory_mib, "refuse frames estimated to need more memory, MiB (default: half the machine's)")
      ->capture_default_str();
  return h;
}

// The filter chain and its frame-wide settings (build_chains), for render, compare and bench.
void add_chain_options(CLI::App* cmd, RenderOptions& o) {
  cmd->add_option("--filter", o.filter, "filters joined by + (crosshatch render --help lists them)")->capture_default_str();
  cmd->add_flag("--outlines", o.outlines, "add the outlines filter to the chain");
  cmd->add_option("--light", o.light, "light direction X,Y,Z in world space (the seed's l_dir)")->capture_default_str();
  cmd->add_option("--background", o.background, "background colour R,G,B in [0, 1]")->capture_default_str();
  cmd->add_flag("--no-model-colors", o.no_model_colors,
                "ignore the model's colours (glTF base colour, COLOR_0): use the filter's colour parameter");
}

int main(int argc, char** argv) {
  CLI::App app{"Crosshatch: a deterministic CPU reference renderer for NPR filters"};
  app.require_subcommand(1);
  RenderOptions ro;
  CLI::App* render_cmd = app.add_subcommand("render", "render a scene with a chain of filters");
  const SceneOptionHandles render_handles = add_scene_options(render_cmd, ro);
  add_chain_options(render_cmd, ro);
  render_cmd->add_flag("--all", ro.all, "render every filter into the folder -o names, plus contact_sheet.png");
  render_cmd->add_option("-o,--output", ro.output, "output image (.png, .exr, .ppm, ...), or folder with --all")
      ->capture_default_str();
  render_cmd->add_flag("--stats", ro.stats, "print each pass's counters: vertices, primitives in, clipped, culled, set up, "
                       "geometry-stage emits, fragments, helpers, depth rejects, discards, written, time per stage");
  render_cmd->add_option("--stats-json", ro.stats_json, "write the same counters as JSON to this file");
  render_cmd->add_option("--probe", ro.probe,
                         "X,Y: print the provenance of that pixel (0,0 top left): every fragment that reached it, pass by pass, "
                         "with its primitive, varyings, output and depth test");
  render_cmd->add_option("--backend", ro.backend, "cpu (the tile rasterizer) or gl (the GLSL twins on OpenGL, headless)")
      ->capture_default_str();
  render_cmd->add_option("--gl-device", ro.gl_device, "GL: auto (a GPU if there is one, else Mesa's llvmpipe) or software")
      ->capture_default_str();
  render_cmd->footer(filters_help());
  RenderOptions co;
  co.output = "compare";
  CLI::App* compare_cmd = app.add_subcommand(
      "compare", "render each filter on the CPU and on GL, report PSNR and differences; exit 1 if one is outside its tolerance");
  const SceneOptionHandles compare_handles = add_scene_options(compare_cmd, co);
  add_chain_options(compare_cmd, co);
  compare_cmd->add_flag("--all", co.all, "every filter, as render --all");
  compare_cmd->add_option("--gl-device", co.gl_device, "auto or software")->capture_default_str();
  compare_cmd->add_option("-o,--output", co.output, "folder for NAME.cpu.png, NAME.gl.png, NAME.diff.png")->capture_default_str();
  RenderOptions so;
  so.output = "stages";
  so.size = "640x480";
  CLI::App* stages_cmd = app.add_subcommand(
      "stages", "write what every stage of one frame produced, and an index.html that walks through them");
  const SceneOptionHandles stages_handles = add_scene_options(stages_cmd, so);
  add_chain_options(stages_cmd, so);
  stages_cmd->add_option("-o,--output", so.output, "folder for the stage images, vertices.csv, stats.json and index.html")
      ->capture_default_str();
  RenderOptions vo;
  vo.output = "verify";
  CLI::App* verify_cmd = app.add_subcommand(
      "verify", "check the frame's visibility and outlines against Embree ray casts; exit 1 if any pixel disagrees");
  const SceneOptionHandles verify_handles = add_scene_options(verify_cmd, vo);
  verify_cmd->add_option("-o,--output", vo.output, "folder for visibility.png and outlines.png")->capture_default_str();
  std::string info_scene, info_gltf_scene;
  CLI::App* info_cmd = app.add_subcommand("info", "print what a scene holds: meshes, triangles, materials, textures, bounds, cameras, warnings");
  info_cmd->add_option("scene", info_scene, "teapot, teapot:N, torus:NUxNV, or a .gltf/.glb file")->required();
  info_cmd->add_option("--gltf-scene", info_gltf_scene, "the glTF scene: its number or name");
  RenderOptions bo;
  bo.size = "1920x1080";
  int bench_frames = 20;
  bool bench_json = false;
  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "time each filter: the median frame time, its spread and the stages (CPU), and against GL with --backend both");
  const SceneOptionHandles bench_handles = add_scene_options(bench_cmd, bo);
  add_chain_options(bench_cmd, bo);
  bench_cmd->add_flag("--all", bo.all, "every filter, as render --all");
  bench_cmd->add_option("--frames", bench_frames, "timed frames per filter and backend")->capture_default_str();
  bench_cmd->add_option("--backend", bo.backend, "cpu, gl or both (alternate frames, and the ratio)")->capture_default_str();
  bench_cmd->add_option("--gl-device", bo.gl_device, "auto or software")->capture_default_str();
  bench_cmd->add_option("--gl-heap", bo.gl_heap,
                        "pinned (glibc's malloc thresholds fixed before the GL context: llvmpipe at its best in every run) or "
                        "default (left alone, as an application that never calls mallopt has them)")
      ->capture_default_str();
  bench_cmd->add_flag("--json", bench_json, "print JSON instead of the table");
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
    auto given = [](const SceneOptionHandles& h, RenderOptions& o) {
      o.line_width_given = h.line_width->count() > 0;
      for (CLI::Option* opt : h.orbit) o.orbit_given = o.orbit_given || opt->count() > 0;
    };
    given(render_handles, ro);
    given(verify_handles, vo);
    given(compare_handles, co);
    given(bench_handles, bo);
    given(stages_handles, so);
    if (render_cmd->parsed()) return render(ro);
    if (verify_cmd->parsed()) return verify(vo);
    if (compare_cmd->parsed()) return compare(co);
    if (bench_cmd->parsed()) return bench(bo, bench_frames, bench_json);
    if (stages_cmd->parsed()) return stages(so);
    if (info_cmd->parsed()) return info(info_scene, info_gltf_scene);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crosshatch: %s\n", e.what());
    return 1;
  }
  return 0;
}
