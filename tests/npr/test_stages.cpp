// Issue 9: a traced frame (FrameTrace) is the same frame, its per-stage files agree with
// each other, and a pixel's provenance ends in the colour the image has.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numeric>
#include <regex>
#include <set>
#include <sstream>

#include "io/image.h"
#include "io/teapot.h"
#include "npr/stages.h"

namespace xh {
namespace {

FrameScene teapot_scene(const Mesh& m, int w, int h) {
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, float(w) / float(h));
  return s;
}

uint64_t sum(const std::vector<uint32_t>& v) { return std::accumulate(v.begin(), v.end(), uint64_t(0)); }

const char* kChains[] = {"diffuse", "toon+outlines", "hatching+outlines", "gooch+sobel", "rim+pixelation", "toon+outlines+sobel+pixelation"};

TEST(FrameTrace, TheTracedFrameIsTheSameFrameAndItsMapsAddUp) {
  const Mesh m = make_teapot(6);
  const int w = 150, h = 110;
  const FrameScene scene = teapot_scene(m, w, h);
  for (const char* name : kChains) {
    for (bool anchored : {false, true}) {
      if (anchored && !std::string(name).ends_with("pixelation")) continue;
      SCOPED_TRACE(std::string(name) + (anchored ? " anchored" : ""));
      FilterChain c = FilterChain::parse(name);
      if (anchored) c.set("pixelation.anchored=true");
      if (c.has("sobel")) c.set("sobel.source=normal");
      Renderer r(2);
      FrameStats plain_stats;
      const Texture plain = render_frame(r, scene, c, w, h, &plain_stats);
      FrameTrace tr;
      tr.probe_x = 70;
      tr.probe_y = 50;
      FrameStats st;
      const Texture traced = render_frame(r, scene, c, w, h, &st, nullptr, &tr);
      EXPECT_EQ(plain.bytes(), traced.bytes());
      EXPECT_EQ(plain_stats.fragments, st.fragments);
      ASSERT_FALSE(tr.passes.empty());
      EXPECT_EQ(tr.passes[0].stage, "surface");
      uint64_t fragments = 0;
      for (const FrameTrace::Pass& p : tr.passes) {
        SCOPED_TRACE(p.name);
        const DrawStats& d = p.draw;
        fragments += d.fragments;
        EXPECT_EQ(sum(p.trace.shaded), d.fragments);  // overdraw sums to fragments shaded
        EXPECT_EQ(sum(p.trace.written), d.fragments_written);
        EXPECT_EQ(sum(p.trace.helpers), d.helper_fragments);
        EXPECT_EQ(sum(p.trace.rasterized), d.fragments + d.early_depth_rejects);
        EXPECT_EQ(d.fragments, d.fragments_written + d.fragments_discarded + d.late_depth_rejects);
        EXPECT_FALSE(p.outputs.empty());
        if (p.stage == "post") {
          EXPECT_FALSE(p.inputs.empty());
        }
      }
      EXPECT_EQ(fragments, st.fragments);
    }
  }
}

// The last fragment written into the probed pixel, over every pass, is the final colour.
TEST(FrameTrace, AProbeEndsInTheFinalColour) {
  const Mesh m = make_teapot(6);
  const int w = 120, h = 90;
  const FrameScene scene = teapot_scene(m, w, h);
  for (const char* name : kChains) {
    FilterChain c = FilterChain::parse(name);
    Renderer r(2);
    int written_somewhere = 0;
    for (int y = 5; y < h; y += 17) {
      for (int x = 3; x < w; x += 13) {
        SCOPED_TRACE(std::string(name) + " at " + std::to_string(x) + "," + std::to_string(y));
        FrameTrace tr;
        tr.probe_x = x;
        tr.probe_y = y;
        const Texture img = render_frame(r, scene, c, w, h, nullptr, nullptr, &tr);
        const FragmentRecord* last = nullptr;
        const FrameTrace::Pass* last_pass = nullptr;
        for (const FrameTrace::Pass& p : tr.passes) {
          for (const FragmentRecord& f : p.trace.probe) {
            if (f.fate == FragmentRecord::Fate::written) last = &f, last_pass = &p;
          }
        }
        const glm::vec4 col = img.read(x, y);
        if (!last) {
          // Nothing wrote it: the background.
          EXPECT_EQ(float_to_unorm8(col.x), float_to_unorm8(c.background.x));
          continue;
        }
        ++written_somewhere;
        ASSERT_GE(last->outputs.size(), 4u);
        // A pass at the block resolution writes the block; the final pass writes the pixel.
        if (last_pass == &tr.passes.back()) {
          for (int k = 0; k < 4; ++k) EXPECT_EQ(float_to_unorm8(last->outputs[size_t(k)]), float_to_unorm8(col[k])) << k;
        }
        const std::string text = describe_probe(tr, img, x, y);
        EXPECT_NE(text.find("final colour written by: pass " + last_pass->name), std::string::npos) << text;
      }
    }
    EXPECT_GT(written_somewhere, 5) << name;
  }
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(Stages, WritesEveryStageAndThePageShowsThemAll) {
  const Mesh m = make_teapot(6);
  const int w = 160, h = 120;
  const FrameScene scene = teapot_scene(m, w, h);
  FilterChain c = FilterChain::parse("toon+outlines+sobel");
  c.set("sobel.source=normal");
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "crosshatch_stages";
  std::filesystem::remove_all(dir);
  Renderer r(2);
  const StagesReport rep = write_stages(r, scene, c, w, h, dir.string());
  // The final image is the frame render_frame draws.
  FilterChain c2 = c;
  Renderer r1(1);
  EXPECT_EQ(render_frame(r1, scene, c2, w, h).bytes(), rep.image.bytes());
  EXPECT_EQ(read_image((dir / "final.png").string()).bytes(), rep.image.bytes());
  // Every file written exists; the page names every image written, and every image it names exists.
  std::set<std::string> pngs;
  for (const std::string& f : rep.files) {
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / f)) << f;
    if (f.ends_with(".png")) pngs.insert(f);
  }
  for (const char* f : {"vertex_wireframe.png", "assembly_adjacency.png", "geometry_emitted.png", "raster_coverage.png",
                        "raster_overdraw.png", "raster_quads.png", "raster_depth.png", "raster_primitives.png", "final.png"}) {
    EXPECT_TRUE(pngs.count(f)) << f;
  }
  const std::string html = read_file(dir / "index.html");
  std::set<std::string> shown;
  const std::regex src("<img src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) shown.insert((*it)[1]);
  EXPECT_EQ(shown, pngs);
  EXPECT_EQ(html.find("http"), std::string::npos) << "the page must not reach the network";
  EXPECT_NE(html.find("toon.num_divisions"), std::string::npos) << "the filter's parameters";
  // The G-buffer's two images and the post pass's input and output.
  EXPECT_TRUE(pngs.count("fragment_2_gbuffer_normals.png"));
  EXPECT_TRUE(pngs.count("post_3_sobel_out.png"));
  // Consistency: the counters in stats.json against the trace, and the histogram of the
  // geometry stage against its invocations and emits.
  const std::string json = read_file(dir / "stats.json");
  const std::regex pass("\"fragments\": (\\d+),.*?\"overdraw_sum\": (\\d+)");
  int passes = 0;
  for (auto it = std::sregex_iterator(json.begin(), json.end(), pass); it != std::sregex_iterator(); ++it, ++passes) {
    EXPECT_EQ((*it)[1], (*it)[2]);
  }
  EXPECT_EQ(passes, int(rep.trace.passes.size()));
  const FrameTrace::Pass& lines = rep.trace.passes[1];
  ASSERT_EQ(lines.stage, "outlines");
  uint64_t inputs = 0, emitted = 0;
  for (size_t n = 0; n < rep.emits_per_input.size(); ++n) inputs += rep.emits_per_input[n], emitted += n * rep.emits_per_input[n];
  EXPECT_EQ(inputs, lines.draw.geometry_invocations);
  EXPECT_EQ(emitted, lines.draw.primitives_out);
  EXPECT_GT(emitted, 0u);
  // The vertex table: one line per shaded vertex up to the limit, gl_Position first.
  const std::string csv = read_file(dir / "vertices.csv");
  EXPECT_EQ(csv.rfind("vertex,gl_Position.x,gl_Position.y,gl_Position.z,gl_Position.w,n.x,n.y,n.z,e.x", 0), 0u) << csv.substr(0, 200);
  const size_t rows = size_t(std::count(csv.begin(), csv.end(), '\n')) - 1;
  EXPECT_EQ(rows, std::min<uint64_t>(1000, rep.trace.passes[0].draw.vertices_shaded));
  // The teapot is open: its rims are border edges; welded seams where the patches meet.
  EXPECT_GT(rep.adjacency.border_edges, 0u);
  EXPECT_GT(rep.adjacency.seam_edges, 0u);
}

TEST(Stages, AnUnwritableFolderIsOneErrorAndNoPage) {
  const Mesh m = make_teapot(2);
  const FrameScene scene = teapot_scene(m, 32, 24);
  FilterChain c = FilterChain::parse("toon");
  const std::filesystem::path file = std::filesystem::path(::testing::TempDir()) / "crosshatch_stages_file";
  { std::ofstream(file) << "x"; }
  Renderer r(1);
  EXPECT_THROW(write_stages(r, scene, c, 32, 24, (file / "sub").string()), std::exception);
  EXPECT_FALSE(std::filesystem::exists(file / "sub" / "index.html"));
}

}  // namespace
}  // namespace xh
