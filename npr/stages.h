// What every stage of one frame produced, for students (crosshatch stages), and the
// provenance of one pixel (crosshatch render --probe). Both come from a traced frame
// (FrameTrace, frame.h; DrawTrace, rasterizer/trace.h): the same frame render_frame draws,
// with the same bytes.
#pragma once

#include <string>
#include <vector>

#include "npr/frame.h"
#include "rasterizer/adjacency.h"

namespace xh {

struct StagesOptions {
  std::string scene_name = "teapot";  // as the page names the scene
  int vertex_rows = 1000;             // vertices.csv: the first N shaded vertices
  int table_rows = 12;                // the page's table of vertex outputs
  int crop = 16;                      // the quad view: a crop of crop x crop pixels ...
  int zoom = 16;                      // ... each drawn as zoom x zoom
};

// What write_stages wrote and found, for its caller and its tests.
struct StagesReport {
  std::vector<std::string> files;  // every file, relative to the folder, index.html last
  FrameTrace trace;
  FrameStats stats;
  Texture image;                   // the final image
  AdjacencyReport adjacency;
  std::vector<uint64_t> emits_per_input;  // geometry stage: inputs that emitted 0, 1, 2... primitives
  int crop_x = 0, crop_y = 0;             // the quad view's lower-left pixel (surface pass)
};

// Renders the frame traced and writes the stage images, vertices.csv, stats.json and an
// index.html that walks through them (no network, no external assets) into `dir`,
// creating it. Throws xh::Error (and leaves no index.html) when a file cannot be written.
StagesReport write_stages(Renderer& r, const FrameScene& scene, FilterChain& chain, int w, int h,
                          const std::string& dir, const StagesOptions& options = {});

// The provenance of the final image's pixel (x, y) (window coordinates, y up) in a frame
// traced with that probe: per pass, every fragment that reached it in order (draw,
// primitive, gl_FragCoord, the interpolated varyings, the fragment stage's output, the
// depth test and its outcome), then which pass, draw and primitive wrote the final colour.
std::string describe_probe(const FrameTrace& trace, const Texture& image, int x, int y);

// A heat map of per-pixel counts (0 white; 1 up to `max` from blue to red), as RGBA8.
Texture heat_map(const std::vector<uint32_t>& counts, int w, int h, uint32_t max);

}  // namespace xh
