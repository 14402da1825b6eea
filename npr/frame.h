// A frame: the passes that render one scene with a chain of filters, in the order a GL
// application would issue them.
//
//   1. surface pass: one surface filter (diffuse, toon, rim, gooch or hatching) into colour
//      and depth; pushed back with polygon offset when outlines follow (lines get none);
//   2. outlines: the silhouette geometry stage over the adjacency index buffer, depth
//      tested against pass 1;
//   3. G-buffer (only for Sobel on normals or depth): normal + distance into RGBA32F;
//   4. post passes, in the order named: sobel (ink over the image), pixelation (block
//      means, then upscale); each reads the previous colour target and writes a new one.
//
// With pixelation's anchored mode, passes 1-3 and any Sobel before it run at the block
// resolution with a snapped projection, and pixelation is only its upscale pass.
//
// Filter names combine with '+': "toon+outlines", "gooch+sobel", "hatching+outlines".
// Parameters are addressed as FILTER.NAME ("toon.num_divisions").
#pragma once

#include <string>
#include <vector>

#include "io/gltf.h"
#include "io/mesh.h"
#include "npr/camera.h"
#include "npr/diffuse.h"
#include "npr/gooch.h"
#include "npr/hatching.h"
#include "npr/outline.h"
#include "npr/pixelation.h"
#include "npr/rim.h"
#include "npr/sobel.h"
#include "npr/toon.h"
#include "rasterizer/renderer.h"

namespace xh {

// Every filter name, in the order --help and --all list them.
const std::vector<std::string>& filter_names();

struct FilterChain {
  std::string surface = "diffuse";   // diffuse | toon | rim | gooch | hatching
  bool outlines = false;
  std::vector<std::string> post;     // "sobel", "pixelation", in order

  // Every filter's parameters, used or not (one --set may precede the choice of filter).
  Diffuse diffuse;
  Toon toon;
  Rim rim;
  Gooch gooch;
  Hatching hatching;
  Outline outline;
  Sobel sobel;
  Pixelation pixelation;

  // Frame-wide settings.
  glm::vec3 background{1.0f, 1.0f, 1.0f};
  glm::vec4 l_dir{-0.4f, -1.0f, -0.6f, 0.0f};  // the seed's light direction, world space
  // Use the model's colours (Mesh::colors) where it has them; false: the surface filter's
  // colour parameter everywhere.
  bool model_colors = true;

  // "toon+outlines" -> a chain; throws xh::Error naming an unknown or doubled filter, or
  // two surface filters.
  static FilterChain parse(const std::string& names);
  std::string name() const;
  bool has(const std::string& filter) const;
  // Sobel on normals or depth: the frame draws the G-buffer too.
  bool needs_gbuffer() const { return has("sobel") && sobel.source != 0; }
  // The surface filter's colour parameter (white for hatching, which draws ink on paper).
  glm::vec3 surface_color() const;

  struct NamedParam {
    std::string filter;
    ParamRef ref;
  };
  std::vector<NamedParam> params();
  // "toon.num_divisions=3": throws xh::Error for an unknown name or a bad value.
  void set(const std::string& assignment);
};

// The scene as the filters see it: one mesh (world space after `model`), its camera.
struct FrameScene {
  const Mesh* mesh = nullptr;
  glm::mat4 model{1.0f};
  Camera camera;
  bool cull_back = false;  // closed meshes only: open ones show their inside
};

struct FrameStats {
  uint64_t fragments = 0;   // shaded, every pass
  uint64_t lines = 0;       // emitted by the outline geometry stage
  int passes = 0;
  // Wall time per stage, summed over the draws (DrawStats), and of the post passes whole.
  double seconds_vertex = 0, seconds_geometry = 0, seconds_setup = 0, seconds_raster = 0, seconds_post = 0;
  // Every draw and post pass of the frame, in order, with its counters (render --stats).
  struct Pass {
    std::string name;  // "toon", "toon (part)" (one per mesh part), "outlines", "gbuffer", "sobel", ...
    DrawStats draw;
  };
  std::vector<Pass> pass_stats;
};

// One pass's counters and stage times as a JSON object, {"pass": NAME, "vertices_shaded":
// ..., "raster_ms": ...}, as render --stats-json and crosshatch stages write them; `extra`
// (", \"key\": value" pairs) goes in before the closing brace.
std::string pass_stats_json(const std::string& name, const DrawStats& d, const std::string& extra = "");

// A frame traced pass by pass (crosshatch stages, render --probe): every pass's draw
// trace (rasterizer/trace.h) and what it left in its targets. Tracing does not change
// the image.
struct FrameTrace {
  // The final image's pixel to follow (window coordinates, y up; -1: none). Passes at
  // pixelation's block resolution follow the block that holds it.
  int probe_x = -1, probe_y = -1;
  struct Image {
    std::string name;  // "colour", "depth", "gbuffer", "image", ...
    Texture texture;
  };
  struct Pass {
    std::string name;   // as FrameStats::Pass, one per pass (a mesh's parts are one)
    std::string stage;  // "surface", "outlines", "gbuffer" or "post"
    int draws = 0;
    DrawStats draw;     // summed over its draws
    DrawTrace trace;    // probe_x/probe_y: the probe in this pass's framebuffer
    std::vector<Image> inputs;   // post passes: the textures they sample
    std::vector<Image> outputs;  // the pass's attachments after it
  };
  std::vector<Pass> passes;
};

// The adjacency index buffer (GL_TRIANGLES_ADJACENCY, adjacency.h) of the last mesh it was
// asked for, rebuilt only when the mesh's indices or positions change: what both backends
// keep between frames for the outline pass.
class AdjacencyCache {
 public:
  // The buffer for m; *rebuilt (when given) says whether it was built anew by this call.
  const std::vector<uint32_t>& get(const Mesh& m, bool* rebuilt = nullptr);

 private:
  std::vector<uint32_t> adjacency_, of_indices_;
  std::vector<glm::vec3> of_positions_;
};

// What a frame allocates, kept for the next one: render targets, the vertex buffer, and
// the adjacency index buffer of the last mesh (rebuilt only when the mesh changes), as a
// GL application keeps its FBOs and buffers between frames. Allocating the 1080p targets
// anew each frame cost more than drawing them on a 2-core VM: the fresh pages fault in,
// and freeing them unmaps them, which with two threads means TLB shootdowns (a toon frame
// took 47 ms instead of 3.7).
class FrameCache {
 public:
  // A texture of that format and size: a kept one if there is one (its texels are left
  // as they were: every pass clears or overwrites its targets), else a new one.
  Texture take(Format format, int width, int height);
  // Keeps t for a later take (the few most recent only).
  void recycle(Texture&& t);

 private:
  friend Texture render_frame(Renderer&, const FrameScene&, FilterChain&, int, int, FrameStats*, FrameCache*, FrameTrace*);
  std::vector<Texture> free_;
  AdjacencyCache adjacency_;
};

// What every pass of a frame reads (attribs.h), as the mesh's own arrays and constants
// (vertex_arrays.h), nothing copied: the mesh's positions, normals (+z where it has none),
// uvs (0 where it has none) and colours, or constant_color in every vertex where it has
// none or use_model_colors is false. The mesh must outlive the draws.
VertexArrays<SurfaceAttribs<float>> surface_arrays(const Mesh& mesh, bool use_model_colors,
                                                   const glm::vec3& constant_color);

// The same vertices interleaved, as one buffer (the GL path's upload, verify's CPU
// stages). Filled on r's threads where r is given.
void surface_vertices(const Mesh& mesh, bool use_model_colors, const glm::vec3& constant_color,
                      std::vector<SurfaceAttribs<float>>& out, Renderer* r = nullptr);

// Renders the frame into an RGBA8 image of w x h. The same inputs give the same bytes on
// any thread count. With a cache, buffers are reused between frames; give the image back
// with cache->recycle when done with it. With a trace, every pass is traced into it.
Texture render_frame(Renderer& r, const FrameScene& scene, FilterChain& chain, int w, int h,
                     FrameStats* stats = nullptr, FrameCache* cache = nullptr, FrameTrace* trace = nullptr);

// What every backend of a frame derives from the scene and the chain before drawing (the
// CPU pipeline here, the GL path in gl/gl_frame.cpp), so the two draw the same passes.
struct FramePlan {
  bool anchored = false;   // pixelation's anchored mode: passes 1-3 at the block resolution
  int pixel_size = 1;
  int sw = 0, sh = 0;      // the size passes 1-3 render at
  Transforms tf;           // snapped when anchored
  bool has_uvs = false;    // the mesh has a uv per vertex
  bool colored = false;    // the model's colours are used
  bool needs_gbuffer = false;
  int hatching_coords = 0;          // hatching.coords, or 1 (screen space) for a mesh without uvs
  float line_width = 1.0f;          // the outlines' glLineWidth at this size
  glm::vec2 offset{0.0f, 0.0f};     // the filled pass's glPolygonOffset, with outlines
  // Where the chain needs a G-buffer (needs_gbuffer), else left as they are:
  float depth_scale = 1.0f;         // the G-buffer's distance unit: 1 / the scene's radius
  glm::vec4 gbuffer_clear{0.0f};    // the G-buffer's background: far away
};
FramePlan plan_frame(const FrameScene& scene, const FilterChain& chain, int w, int h);

// Whether a part of the mesh is drawn with its base colour texture (throws xh::Error for a
// part outside the index buffer).
bool part_textured(const Mesh& mesh, const Mesh::Part& part, const FramePlan& plan);

// The tonal art map every hatching frame samples: made once, on first use.
const TonalArtMap& shared_tonal_art_map();

// The memory a frame needs, so a caller can refuse a frame before allocating it. Measured
// (peak resident size of `crosshatch render`, 1080p against 4K, teapot:48 against
// teapot:96): 12 bytes per pixel for the surface pass (colour, depth, output), 20 more
// with the G-buffer (Sobel on normals or depth), 4 more per post pass; about 300 bytes
// per triangle (the mesh, shaded vertices, setup and bins, adjacency).
inline constexpr uint64_t kFrameBytesPerPixel = 12, kGBufferBytesPerPixel = 20, kPostBytesPerPixel = 4;
inline constexpr uint64_t kFrameBytesPerTriangle = 300;
uint64_t estimate_frame_bytes(const FilterChain& chain, int w, int h, uint64_t triangles);

// The benchmark scene of issue 10 around a torus mesh (make_torus): the default Camera
// (eye (0, 2, 3.6) looking at the origin, 40 degrees, near 0.5, far 20), the model rotated
// by torus_benchmark_model(), back faces culled.
FrameScene torus_benchmark_scene(const Mesh& torus);

// A camera that frames the mesh's bounding sphere, from `azimuth` and `elevation` degrees
// (0, 0: looking down -z; positive elevation from above) at `distance` radii (0: fit the
// sphere in the view), with a vertical field of view of fov degrees.
Camera orbit_camera(const Mesh& m, float aspect, float azimuth = 30.0f, float elevation = 25.0f,
                    float distance = 0.0f, float fov = 40.0f);

// A glTF camera node as a Camera: the eye at the node's origin, looking down its -z with
// its +y up (glTF 2.0 §3.10.1), yfov or ymag, znear, zfar. An infinite perspective (no
// zfar) gets a far plane just beyond the mesh. aspectRatio is not used: the image's
// aspect is (choose --size to match it).
Camera gltf_camera(const GltfCamera& c, const Mesh& m);

}  // namespace xh
