// Setup side of the hand-off between setup and the tile workers (cf. Mesa's
// lp_setup.h / lp_scene.h): primitives are clipped, projected, snapped, culled and turned
// into SetupTri records, then binned into the screen tiles their bounding box touches.
// Writers: one setup job per chunk of consecutive primitives, each into its own Chunk.
// Readers: the tile workers (raster.h), each tile reading every chunk's bin for that
// tile in chunk order and each bin in order, so primitives reach a tile in submission
// order whatever the thread count.
//
// Numbers, stated once:
// - Window coordinates are snapped to 1/256 pixel (8 sub-pixel bits, GL_SUBPIXEL_BITS = 8)
//   and held as 32-bit integers; edge functions are evaluated exactly in 64-bit integers.
// - x and y are clipped to a guard band of +-2^15 pixels (so |coordinate| < 2^23 in fixed
//   point and differences fit 2^24); near and far are clipped exactly (GL 4.5 §13.5).
// - Pixel centres are at (x + 1/2, y + 1/2) with y up (GL 4.5 §14.6.1).
// - Fill rule: a centre exactly on an edge belongs to the triangle if that edge is a top
//   edge (horizontal, interior below it) or a left edge (interior to its right), in GL's
//   y-up window coordinates. So a centre on an edge shared by two triangles is drawn once.
// - Interpolation planes come from the original, unclipped triangle by homogeneous
//   rasterization (Olano and Greer 1997): with h_i = the vertices' homogeneous window
//   coordinates (X w, Y w, w), a_i(X, Y) = rows of [h0 h1 h2]^-1 applied to (X, Y, 1) are
//   b_i / w, b the triangle's own barycentrics. Then 1/w = sum a_i, perspective-correct
//   weights are a_i / sum a_i (GL 4.5 eq. 14.9), window-space (noperspective) weights
//   are a_i w_i, and depth is linear in window space (eq. 14.10). Clipping decides only
//   coverage: every piece of a clipped triangle interpolates exactly as the whole would,
//   with no attribute clipped, rounded or rebuilt from a sliver.
#pragma once

#include <cstdint>
#include <vector>

#include "rasterizer/program.h"
#include "rasterizer/state.h"
#include "rasterizer/texture.h"

namespace xh {

inline constexpr int kSubpixelBits = 8;
inline constexpr int kSubpixels = 1 << kSubpixelBits;
inline constexpr int kTileSize = 64;       // pixels; a multiple of the 4x4 block
inline constexpr int kGuardBand = 1 << 15;  // pixels either side of the origin

// Lines and points (GL 4.5 §14.4, §14.5), also stated once:
// - A width-1 line produces the pixels whose diamond |x - xc| + |y - yc| < 1/2 the
//   segment exits (§14.5.1), decided exactly in integers on the snapped endpoints: a
//   strip's shared vertex is drawn once, by the segment that leaves it.
// - A wider line is GL's non-antialiased wide line (§14.5.2.1): the same columns (x-major)
//   or rows (y-major), each extended to a run of round(width) pixels across the line, so
//   its width in pixels is constant.
// - Values along a line use t = (p - pa).(pb - pa) / |pb - pa|^2 of the fragment centre
//   (eq. 14.2), perspective-corrected with the endpoints' w; clipping (near, far, guard
//   band) shortens the segment, and t runs over the visible part.
// - A point of size s covers the pixels whose centres lie in the square of side s around
//   it, left and bottom sides included (§14.4); a point whose vertex is outside the view
//   volume is discarded (§13.5). gl_FrontFacing is true for both.
enum class PrimKind : uint8_t { triangle, line, point };

// One triangle (or one piece of a clipped one), line or point ready to rasterize. Edge k
// of a triangle is opposite corner k of the piece, in counter-clockwise window order.
// Two cache lines (128 bytes, aligned): a dense mesh writes one per covering triangle each
// frame and the tiles read it back (about 44 MB for the 1M-triangle torus at 1080p), so
// fields one kind never reads share space with another's, the box is 16-bit (it lies in
// the render area, at most kMaxTextureSize = 2^14 pixels across), and what the vertices
// hold is read from them (the clip w of noperspective weights: make_varyings). What their
// bytes cost: padded from 144 to 192 bytes, they made that frame 2.3 ms slower (of 23.3,
// 2 threads); 144 -> 128 gained 1-1.5% there.
struct alignas(128) SetupTri {
  union {
    struct {  // triangles; points and lines have none
      int32_t A[3], B[3];  // E_k(x, y) = A_k x + B_k y + C_k, in sub-pixel units
      int64_t C[3];        // fill-rule bias folded in: a sample is inside iff E_k >= 0 for all k
    };
    struct {  // lines: the visible segment's snapped endpoints (sub-pixel units) in drawing
              // order, its direction, width in whole pixels, and whether it is x-major
      int32_t lx, ly, ldx, ldy, lwidth;
      bool xmajor;
    };
  };
  int16_t x0, y0, x1, y1;  // pixel-centre bounding box, inclusive, inside the render area (set_box)
  // Planes p(x, y) = p.o + p.x dx + p.y dy with (dx, dy) measured from the centre of pixel
  // (x0, y0), ox() and oy(): small, so float evaluation keeps its precision where the
  // pixels are.
  float a1[3], a2[3];  // b_1 / w and b_2 / w of the original triangle's vertices 1 and 2
  float q[3];          // 1/w = a0 + a1 + a2
  float z[3];          // window depth, polygon offset included
  uint32_t v[3];       // post-transform indices of the original triangle's vertices
  uint32_t prim_id;    // gl_PrimitiveID
  bool front;          // gl_FrontFacing
  PrimKind kind;
  // The planes' origin, the centre of pixel (x0, y0): exact in float (|x0|, |y0| <= 2^15),
  // so setup's double plane arithmetic and the tiles' float one start from the same point.
  float ox() const { return static_cast<float>(x0) + 0.5f; }
  float oy() const { return static_cast<float>(y0) + 0.5f; }
  // Sets the box from a non-empty one inside the render area (so every bound fits 16 bits).
  void set_box(int bx0, int by0, int bx1, int by1) {
    x0 = static_cast<int16_t>(bx0);
    y0 = static_cast<int16_t>(by0);
    x1 = static_cast<int16_t>(bx1);
    y1 = static_cast<int16_t>(by1);
  }
};
static_assert(sizeof(SetupTri) == 128);
static_assert(kMaxTextureSize <= 32767);  // the box's 16 bits

// The sub-pixel coordinate of the centre of pixel column or row p.
inline int64_t pixel_centre(int64_t p) { return p * kSubpixels + kSubpixels / 2; }
// Edge function k of a triangle at the sub-pixel point (sx, sy): the point is inside the
// edge iff the value is >= 0 (setup, binning and the tiles all decide with this one).
inline int64_t edge_at(const SetupTri& t, int k, int64_t sx, int64_t sy) {
  return int64_t(t.A[k]) * sx + int64_t(t.B[k]) * sy + t.C[k];
}
// The greatest and the least value of edge function k over the pixel centres of the
// rectangle [x0, x1] x [y0, y1]: the function is linear, so each is at a corner.
inline int64_t edge_max(const SetupTri& t, int k, int x0, int y0, int x1, int y1) {
  return edge_at(t, k, pixel_centre(t.A[k] > 0 ? x1 : x0), pixel_centre(t.B[k] > 0 ? y1 : y0));
}
inline int64_t edge_min(const SetupTri& t, int k, int x0, int y0, int x1, int y1) {
  return edge_at(t, k, pixel_centre(t.A[k] > 0 ? x0 : x1), pixel_centre(t.B[k] > 0 ? y0 : y1));
}

// What setup dropped, per chunk (the Renderer sums them into DrawStats).
struct SetupCounters {
  uint64_t clipped_away = 0;  // primitives wholly outside the view volume, or with a non-finite position
  uint64_t clipped = 0;       // primitives cut by a clip plane and kept in pieces
  uint64_t culled = 0;        // triangles (or pieces) culled by their facing (glCullFace)
  uint64_t empty = 0;         // no area, or no pixel centre of the render area inside its box,
                              // or (boxes of up to 16 centres, tested exactly) inside itself
};

// Triangles whose interpolation planes are still to be computed (setup.cpp): up to eight
// pieces with their edges, box and facing set up, and the clip-space positions of the
// triangle each comes from. A piece's planes are a chain of some seventy dependent double
// operations with a division in the middle, run for one triangle at a time before (setup
// was 25% of the teapot's frame at 512x512). A batch runs its chains side by side as the
// lanes of vectors, the same operations in the same order on each, so the same bits:
// setup of the teapot at 512x512, 0.70 -> 0.57 ms on one thread, 0.42 -> 0.34 on two.
struct PlaneBatch {
  static constexpr int kLanes = 8;
  SetupTri tri[kLanes];
  float ox[kLanes] = {}, oy[kLanes] = {};  // tri[l].ox(), tri[l].oy()
  // Clip position (x, y, z, w) of vertex i of the triangle lane l comes from.
  float x[3][kLanes] = {}, y[3][kLanes] = {}, z[3][kLanes] = {}, w[3][kLanes] = {};
  int n = 0;  // lanes in use
};

// Per chunk of primitives: its setup output and its bins. Reused from frame to frame
// (vectors keep their capacity: no allocation per frame once warm). Each chunk on its own
// cache lines: two workers set up neighbouring chunks at once, and every triangle writes
// its chunk's counters and the end of its record vector, which would otherwise share a
// line with the next chunk's.
struct alignas(64) Chunk {
  std::vector<SetupTri> tris;
  SetupCounters counters;
  std::vector<std::vector<uint32_t>> bins;  // per tile: indices into tris, in order
  PlaneBatch pending;  // triangles set up but for their planes: not yet in tris or bins
};

// Everything setup needs to know about the draw and the target.
struct SetupParams {
  // Viewport transform (GL 4.5 §13.6.1) and depth range.
  double vp_x = 0, vp_y = 0, vp_w = 0, vp_h = 0;
  double depth_near = 0, depth_far = 1;
  // Render area: pixels inside viewport, scissor and framebuffer, inclusive.
  int area_x0 = 0, area_y0 = 0, area_x1 = -1, area_y1 = -1;
  CullFace cull = CullFace::none;
  FrontFace front_face = FrontFace::ccw;
  bool polygon_offset = false;
  float offset_factor = 0, offset_units = 0;
  int line_width = 1;       // pixels, rounded (§14.5.2.1)
  double point_size = 1.0;  // pixels
  int stride = 4;           // floats per post-transform vertex: 4 (gl_Position) + varyings
  int tiles_x = 0, tiles_y = 0;
  bool wide = false;  // compute plane batches with AVX-512 (the Renderer's Isa; same bits)
  // Guard-band clip planes in NDC: x <= gx1 w, x >= gx0 w, same for y.
  double gx0 = -1, gx1 = 1, gy0 = -1, gy1 = 1;
};

SetupParams make_setup_params(const DrawState& s, int fb_width, int fb_height, int stride);

// A post-transform vertex after the perspective divide and viewport transform, snapped,
// with its clip outcode: computed once per vertex (project_vertices), not once per
// triangle that uses it. Two triangles sharing a vertex see the same bits.
struct WinVertex {
  int32_t X, Y;      // window position, sub-pixel units
  uint32_t outcode;  // bit p: outside clip plane p; kNonFinite: a coordinate is NaN or inf
  // Pads the record to 16 bytes, so that the triage reads each vertex as one 16-byte load
  // and transposes sixteen of them in registers (setup.cpp triage_avx512).
  uint32_t unused;  // 0
};
static_assert(sizeof(WinVertex) == 16);
inline constexpr uint32_t kNonFinite = 1u << 31;

// Fills win[v] for every vertex v in [begin, end) of the post-transform buffer `pt`.
void project_vertices(const float* pt, size_t begin, size_t end, const SetupParams& sp,
                      WinVertex* win);

// project_vertices of the vertices ids[0 .. n - 1] (n <= 16), whose clip positions are
// lane i of clip[0 .. 3] (x, y, z, w): the same records, from the vertex stage, while it
// still holds the positions (AVX-512 only: sp.wide).
void project_lanes(const float (&clip)[4][16], const uint32_t* ids, int n, const SetupParams& sp, WinVertex* win);

// Clips, sets up and bins one input triangle (post-transform vertices r0, r1, r2).
// Appends 0..n SetupTris to `chunk`, in order, possibly later: a chunk's last pieces reach
// its tris and bins at finish_chunk.
void setup_triangle(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                    uint32_t r2, uint32_t prim_id, const SetupParams& sp, Chunk& chunk);
// Up to kSetupGroup consecutive triangles: corners r[0][i], r[1][i], r[2][i] and
// gl_PrimitiveID id[i] of triangle i < n.
inline constexpr int kSetupGroup = 16;
struct TriangleGroup {
  uint32_t r[3][kSetupGroup];
  uint32_t id[kSetupGroup];
  int n = 0;
};
// setup_triangle for each triangle of the group, in order; where the renderer uses
// AVX-512 the group is first triaged sixteen at a time (setup.cpp).
void setup_triangles(const float* pt, const WinVertex* win, const TriangleGroup& g, const SetupParams& sp,
                     Chunk& chunk);
// Sets up and bins the triangles still pending in `chunk` (chunk.pending): once, after the
// chunk's last primitive.
void finish_chunk(const SetupParams& sp, Chunk& chunk);

// Clips, sets up and bins one line (r0 -> r1) or point (r).
void setup_line(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                uint32_t prim_id, const SetupParams& sp, Chunk& chunk);
void setup_point(const float* pt, const WinVertex* win, uint32_t r, uint32_t prim_id,
                 const SetupParams& sp, Chunk& chunk);

// Diamond-exit test (GL 4.5 §14.5.1) of the line t against the pixel whose centre is
// (xc, yc) in sub-pixel units, exact in integers.
bool diamond_exit(const SetupTri& t, int64_t xc, int64_t yc);

// Resets a chunk for a new draw with `tiles` bins.
void reset_chunk(Chunk& chunk, int tiles);

}  // namespace xh
