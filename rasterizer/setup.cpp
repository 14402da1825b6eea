// Clipping, projection, snapping, culling, triangle setup and binning (see setup.h).
#include "rasterizer/setup.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cpuid.h>
#include <cstring>
#include <limits>

#include "rasterizer/simd.h"

namespace xh {

namespace {

constexpr int kPlanes = 6;  // near, far, x-min, x-max, y-min, y-max
constexpr int kSmallBox = 16;  // pixel centres: setup_piece tests boxes this small itself
constexpr int kMaxPolygon = 3 + kPlanes;

struct Clip {  // a clip-space position, in double from here on
  double x, y, z, w;
};

inline Clip to_clip(const float* v) { return {double(v[0]), double(v[1]), double(v[2]), double(v[3])}; }

// Signed distance of a clip-space point to plane p: inside where >= 0 (GL 4.5 §13.5:
// -w <= z <= w; x and y against the guard band, not the view volume, so that most
// triangles that leave the viewport need no clipping at all).
inline double plane_distance(int p, const Clip& v, const SetupParams& sp) {
  switch (p) {
    case 0: return v.z + v.w;
    case 1: return v.w - v.z;
    case 2: return v.x - sp.gx0 * v.w;
    case 3: return sp.gx1 * v.w - v.x;
    case 4: return v.y - sp.gy0 * v.w;
    default: return sp.gy1 * v.w - v.y;
  }
}

inline unsigned outcode(const Clip& v, const SetupParams& sp) {
  unsigned c = 0;
  for (int p = 0; p < kPlanes; ++p) c |= (plane_distance(p, v, sp) < 0.0 ? 1u : 0u) << p;
  return c;
}

inline bool finite4(const float* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]);
}

// The point where edge (in -> out) meets the plane, computed from the inside vertex
// towards the outside one, so that two triangles sharing the edge get the same bits
// whichever way round they list it (no cracks along clipped shared edges).
inline Clip intersect(const Clip& in, const Clip& out, double din, double dout) {
  const double t = din / (din - dout);
  return {in.x + t * (out.x - in.x), in.y + t * (out.y - in.y), in.z + t * (out.z - in.z),
          in.w + t * (out.w - in.w)};
}

// Requests the cache line at p for writing (PREFETCHW where the processor has it: CPUID
// 0x80000001 ECX bit 8, AMD's and Intel's since Broadwell; a read prefetch elsewhere).
inline bool cpu_has_prefetchw() {
  static const bool has = [] {
    unsigned a = 0, b = 0, c = 0, d = 0;
    return __get_cpuid(0x80000001u, &a, &b, &c, &d) && (c >> 8 & 1u);
  }();
  return has;
}
inline void prefetch_for_write(const void* p) {
  if (cpu_has_prefetchw()) asm volatile("prefetchw %0" ::"m"(*static_cast<const char*>(p)));
  else __builtin_prefetch(p, 1);
}

inline int64_t floor_div(int64_t a, int64_t b) {
  int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

// Perspective divide, viewport transform (GL 4.5 §13.6.1) and snapping. Only called for
// points inside the clip volume (w > 0, inside the guard band).
inline WinVertex project(const Clip& v, const SetupParams& sp) {
  const double nx = v.x / v.w, ny = v.y / v.w;
  const double xw = sp.vp_x + (nx + 1.0) * (sp.vp_w * 0.5);
  const double yw = sp.vp_y + (ny + 1.0) * (sp.vp_h * 0.5);
  constexpr double lim = double(kGuardBand) * kSubpixels;
  WinVertex r;
  r.X = static_cast<int32_t>(std::clamp(std::floor(xw * kSubpixels + 0.5), -lim, lim));
  r.Y = static_cast<int32_t>(std::clamp(std::floor(yw * kSubpixels + 0.5), -lim, lim));
  r.outcode = 0;
  r.unused = 0;
  return r;
}

// The original triangle, for the interpolation planes (setup.h): its post-transform
// vertices (clip position first) and their indices.
struct Source {
  const float* pos[3];
  uint32_t v[3];
  uint32_t prim_id;
};

// The planes of a batch's lanes (setup.h), before they are rounded to float.
struct PlaneLanes {
  static constexpr int L = PlaneBatch::kLanes;
  double a1[3][L], a2[3][L], q[3][L], z[3][L];  // {o, x, y} of each plane
  bool ok[L];  // false: degenerate (the triangle's plane passes through the eye)
};

// Interpolation planes, relative to the centre of pixel (x0, y0): rows of the inverse of
// M = [h0 h1 h2], h_i = (hx_i - ox w_i, hy_i - oy w_i, w_i) with (hx_i, hy_i) = (X w, Y w)
// the homogeneous window coordinates of vertex i, are the planes of a_i = b_i / w over
// (dx, dy, 1). All lanes at once in vectors of eight doubles; every lane takes the steps
// of the one-triangle formula in its order (no FMA: -ffp-contract=off), so the same bits.
typedef double v8d __attribute__((vector_size(64)));
typedef float v8f __attribute__((vector_size(32)));
typedef int64_t v8l __attribute__((vector_size(64)));
XH_INLINE v8d lanes(const float (&a)[PlaneBatch::kLanes]) {
  v8f f;
  std::memcpy(&f, a, sizeof(f));
  return __builtin_convertvector(f, v8d);
}
XH_INLINE void store_lanes(double (&a)[PlaneBatch::kLanes], v8d v) { std::memcpy(a, &v, sizeof(v)); }
XH_INLINE void plane_lanes_body(const PlaneBatch& b, const SetupParams& sp, PlaneLanes& out) {
  constexpr int L = PlaneBatch::kLanes;
  static_assert(L == 8);
  const double cx = sp.vp_x + sp.vp_w * 0.5, sx = sp.vp_w * 0.5;
  const double cy = sp.vp_y + sp.vp_h * 0.5, sy = sp.vp_h * 0.5;
  const double zs = (sp.depth_far - sp.depth_near) * 0.5, zo = (sp.depth_near + sp.depth_far) * 0.5;
  const v8d ox = lanes(b.ox), oy = lanes(b.oy);
  v8d h[3][3];
  for (int i = 0; i < 3; ++i) {
    // Homogeneous window coordinates: (X w, Y w) with X = vx + (x/w + 1) vw / 2.
    const v8d x = lanes(b.x[i]), y = lanes(b.y[i]), w = lanes(b.w[i]);
    const v8d hx = cx * w + sx * x, hy = cy * w + sy * y;
    h[i][0] = hx - ox * w;
    h[i][1] = hy - oy * w;
    h[i][2] = w;
  }
  v8d row[3][3];
  for (int i = 0; i < 3; ++i) {
    const v8d* p = h[(i + 1) % 3];
    const v8d* q = h[(i + 2) % 3];
    row[i][0] = p[1] * q[2] - p[2] * q[1];
    row[i][1] = p[2] * q[0] - p[0] * q[2];
    row[i][2] = p[0] * q[1] - p[1] * q[0];
  }
  const v8d det = h[0][0] * row[0][0] + h[0][1] * row[0][1] + h[0][2] * row[0][2];
  // Non-zero and finite (x - x is 0 exactly for finite x, NaN for infinities and NaN).
  const v8l ok = ((det > 0.0) | (det < 0.0)) & ((det - det) == 0.0);
  for (int l = 0; l < L; ++l) out.ok[l] = ok[l] != 0;
  const v8d inv = 1.0 / det;
  v8d pl[3][3];  // pl[i] = {o, x, y} of the plane of a_i
  for (int i = 0; i < 3; ++i) {
    pl[i][0] = row[i][2] * inv;
    pl[i][1] = row[i][0] * inv;
    pl[i][2] = row[i][1] * inv;
  }
  const v8d z0 = lanes(b.z[0]), z1 = lanes(b.z[1]), z2 = lanes(b.z[2]);
  for (int k = 0; k < 3; ++k) {
    store_lanes(out.a1[k], pl[1][k]);
    store_lanes(out.a2[k], pl[2][k]);
    store_lanes(out.q[k], pl[0][k] + pl[1][k] + pl[2][k]);
    // NDC z = sum a_i z_i; window z = ndc * (f - n) / 2 + (n + f) / 2.
    const v8d nz = pl[0][k] * z0 + pl[1][k] * z1 + pl[2][k] * z2;
    store_lanes(out.z[k], k == 0 ? nz * zs + zo : nz * zs);
  }
}
XH_FLATTEN void plane_lanes_generic(const PlaneBatch& b, const SetupParams& sp, PlaneLanes& out) {
  plane_lanes_body(b, sp, out);
}
__attribute__((target("avx512f,avx512dq,avx512vl"))) XH_FLATTEN void plane_lanes_avx512(const PlaneBatch& b,
                                                                                        const SetupParams& sp,
                                                                                        PlaneLanes& out) {
  plane_lanes_body(b, sp, out);
}

// Appends t to the chunk and to the bins of the tiles its box touches; `keep(tx, ty)`
// may reject a tile.
template <class Keep>
void bin(const SetupTri& t, const SetupParams& sp, Chunk& chunk, Keep keep) {
  const uint32_t index = static_cast<uint32_t>(chunk.tris.size());
  chunk.tris.push_back(t);
  for (int ty = t.y0 / kTileSize; ty <= t.y1 / kTileSize; ++ty) {
    for (int tx = t.x0 / kTileSize; tx <= t.x1 / kTileSize; ++tx) {
      if (keep(tx, ty)) chunk.bins[static_cast<size_t>(ty) * sp.tiles_x + tx].push_back(index);
    }
  }
}

// Appends a triangle to the chunk and to the bins of the tiles it covers part of.
void append_triangle(const SetupTri& t, const SetupParams& sp, Chunk& chunk) {
  const bool one_tile = t.x0 / kTileSize == t.x1 / kTileSize && t.y0 / kTileSize == t.y1 / kTileSize;
  bin(t, sp, chunk, [&](int tx, int ty) {
    if (one_tile) return true;
    // Skip tiles the triangle's bounding box touches but the triangle does not: an edge
    // whose best sample of the tile is still outside rejects the tile.
    const int x0 = std::max<int>(tx * kTileSize, t.x0), x1 = std::min<int>(tx * kTileSize + kTileSize - 1, t.x1);
    const int y0 = std::max<int>(ty * kTileSize, t.y0), y1 = std::min<int>(ty * kTileSize + kTileSize - 1, t.y1);
    for (int k = 0; k < 3; ++k) {
      if (edge_max(t, k, x0, y0, x1, y1) < 0) return false;
    }
    return true;
  });
}

// Computes the pending lanes' planes and appends them, in order; a degenerate one is
// dropped as empty.
__attribute__((noinline)) void flush_planes(const SetupParams& sp, Chunk& chunk) {
  PlaneBatch& b = chunk.pending;
  if (b.n == 0) return;
  PlaneLanes pl;
  if (sp.wide) plane_lanes_avx512(b, sp, pl);
  else plane_lanes_generic(b, sp, pl);
  for (int l = 0; l < b.n; ++l) {
    if (!pl.ok[l]) {
      ++chunk.counters.empty;
      continue;
    }
    SetupTri& t = b.tri[l];
    double& z0 = pl.z[0][l];
    if (sp.polygon_offset) {
      // GL 4.5 §14.6.5: o = m * factor + r * units, m the maximum depth slope, r the
      // smallest resolvable difference; for a float depth buffer r = 2^(e - 23) with e the
      // exponent of the primitive's largest depth (here: at its box's corners).
      const double zx = pl.z[1][l], zy = pl.z[2][l];
      const double m = std::max(std::abs(zx), std::abs(zy));
      const double wx = t.x1 - t.x0, wy = t.y1 - t.y0;
      const double zmax = std::max({std::abs(z0), std::abs(z0 + zx * wx), std::abs(z0 + zy * wy),
                                    std::abs(z0 + zx * wx + zy * wy)});
      int e = 0;
      std::frexp(zmax, &e);  // zmax = f 2^e, f in [0.5, 1): the IEEE exponent is e - 1
      const double r = zmax > 0.0 ? std::ldexp(1.0, e - 1 - 23) : std::ldexp(1.0, -149);
      z0 += m * double(sp.offset_factor) + r * double(sp.offset_units);
    }
    // The planes go straight into the appended record: written into the batch's copy
    // first, they were still in the store buffer when the copy read them back in wider
    // loads, which cannot be forwarded from narrower stores and wait for them.
    append_triangle(t, sp, chunk);
    SetupTri& r = chunk.tris.back();
    for (int k = 0; k < 3; ++k) {
      r.a1[k] = static_cast<float>(pl.a1[k][l]);
      r.a2[k] = static_cast<float>(pl.a2[k][l]);
      r.q[k] = static_cast<float>(pl.q[k][l]);
      r.z[k] = static_cast<float>(pl.z[k][l]);
    }
  }
  b.n = 0;
}

// Whether a pixel centre of t's box (at most kSmallBox of them) is inside t, as the tile
// decides it (edge_at >= 0 for every edge). (Testing a box of up to 4 x 4 centres in the
// 16 lanes of a vector at once, instead of this loop with its early exit, made setup of
// the 1M-triangle torus slower: 14.3 -> 15.8 ms at 1080p on 2 threads.)
XH_INLINE bool covers_a_centre(const SetupTri& t) {
  for (int y = t.y0; y <= t.y1; ++y) {
    for (int x = t.x0; x <= t.x1; ++x) {
      const int64_t sx = pixel_centre(x), sy = pixel_centre(y);
      if (edge_at(t, 0, sx, sy) >= 0 && edge_at(t, 1, sx, sy) >= 0 && edge_at(t, 2, sx, sy) >= 0) return true;
    }
  }
  return false;
}

// The end of a piece's setup, once its edges, box and facing are in t (the batch's next
// record): a small piece whose box holds a few pixel centres may still cover none of them
// (the 1M-triangle torus at 1080p: a third of the triangles that survive culling). Those
// centres are tested here, exactly as the tile does (raster.h), and a piece that covers
// none is dropped before its planes are computed, stored, binned and walked. Then the
// batch's lane: its clip-space vertices are read only now.
// `covered`: the piece is known to cover a pixel centre (triage_avx512 tested it).
XH_INLINE void finish_piece(SetupTri& t, const Source& src, const SetupParams& sp, Chunk& chunk, bool covered) {
  if (!covered && int64_t(t.x1 - t.x0 + 1) * (t.y1 - t.y0 + 1) <= kSmallBox && !covers_a_centre(t)) {
    ++chunk.counters.empty;
    return;
  }
  PlaneBatch& batch = chunk.pending;
  const int l = batch.n;
  batch.ox[l] = t.ox();
  batch.oy[l] = t.oy();
  for (int i = 0; i < 3; ++i) {
    batch.x[i][l] = src.pos[i][0];
    batch.y[i][l] = src.pos[i][1];
    batch.z[i][l] = src.pos[i][2];
    batch.w[i][l] = src.pos[i][3];
  }
  for (int k = 0; k < 3; ++k) t.v[k] = src.v[k];
  t.prim_id = src.prim_id;
  if (++batch.n == PlaneBatch::kLanes) flush_planes(sp, chunk);
}

// Sets up one counter-clockwise-or-not piece with corners a, b, c (snapped) of the
// original triangle `src`. Its clip-space vertices are read only once the piece is known
// to cover a pixel centre, so culled and empty triangles (more than half of a dense
// mesh's) never read them.
// `covered`: the piece is known to cover a pixel centre (triage_avx512 tested it).
XH_INLINE void setup_piece(WinVertex pa, WinVertex pb, WinVertex pc, const Source& src, const SetupParams& sp,
                           Chunk& chunk, bool covered = false) {
  const WinVertex a = pa;
  WinVertex b = pb, c = pc;
  int64_t area2 = int64_t(b.X - a.X) * (c.Y - a.Y) - int64_t(c.X - a.X) * (b.Y - a.Y);
  if (area2 == 0) {  // zero area: no sample can be inside
    ++chunk.counters.empty;
    return;
  }
  const bool ccw = area2 > 0;
  // Facing from the sign of the window-space area (GL 4.5 §14.6.1, eq. 14.8). A piece of
  // a clipped triangle keeps the winding of its triangle.
  const bool front = ccw == (sp.front_face == FrontFace::ccw);
  if (sp.cull == CullFace::front_and_back || (sp.cull == CullFace::front && front) ||
      (sp.cull == CullFace::back && !front)) {
    ++chunk.counters.culled;
    return;
  }
  if (!ccw) std::swap(b, c);
  const WinVertex* v[3] = {&a, &b, &c};

  // Built in the batch's next lane, which counts only once the piece is kept.
  PlaneBatch& batch = chunk.pending;
  SetupTri& t = batch.tri[batch.n];
  t.kind = PrimKind::triangle;
  const int32_t minX = std::min({a.X, b.X, c.X}), maxX = std::max({a.X, b.X, c.X});
  const int32_t minY = std::min({a.Y, b.Y, c.Y}), maxY = std::max({a.Y, b.Y, c.Y});
  // Pixel centres X * 256 + 128 inside the box.
  constexpr int half = kSubpixels / 2;
  const int64_t x0 = std::max<int64_t>(floor_div(minX - half + kSubpixels - 1, kSubpixels), sp.area_x0);
  const int64_t x1 = std::min<int64_t>(floor_div(maxX - half, kSubpixels), sp.area_x1);
  const int64_t y0 = std::max<int64_t>(floor_div(minY - half + kSubpixels - 1, kSubpixels), sp.area_y0);
  const int64_t y1 = std::min<int64_t>(floor_div(maxY - half, kSubpixels), sp.area_y1);
  if (x0 > x1 || y0 > y1) {  // between pixel centres, or outside the area
    ++chunk.counters.empty;
    return;
  }
  t.set_box(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1), static_cast<int>(y1));

  for (int k = 0; k < 3; ++k) {
    const WinVertex& i = *v[(k + 1) % 3];
    const WinVertex& j = *v[(k + 2) % 3];
    const int32_t dx = j.X - i.X, dy = j.Y - i.Y;
    t.A[k] = -dy;
    t.B[k] = dx;
    t.C[k] = -(int64_t(t.A[k]) * i.X + int64_t(t.B[k]) * i.Y);
    // Top-left rule: a sample exactly on the edge (E = 0) is inside only for a left edge
    // (going down, counter-clockwise in y-up coordinates) or a top edge (horizontal,
    // going left). Elsewhere E must be >= 1.
    const bool top_left = dy < 0 || (dy == 0 && dx < 0);
    if (!top_left) t.C[k] -= 1;
  }
  t.front = front;
  finish_piece(t, src, sp, chunk, covered);
}
}  // namespace

SetupParams make_setup_params(const DrawState& s, int fb_width, int fb_height, int stride) {
  SetupParams sp;
  sp.vp_x = s.viewport.x;
  sp.vp_y = s.viewport.y;
  sp.vp_w = s.viewport.width;
  sp.vp_h = s.viewport.height;
  // glDepthRange values are clamped to [0, 1] (GL 4.5 §13.6.1).
  sp.depth_near = double(std::clamp(s.depth_near, 0.0f, 1.0f));
  sp.depth_far = double(std::clamp(s.depth_far, 0.0f, 1.0f));
  int x0 = std::max(0, s.viewport.x), y0 = std::max(0, s.viewport.y);
  int x1 = std::min(fb_width, s.viewport.x + s.viewport.width) - 1;
  int y1 = std::min(fb_height, s.viewport.y + s.viewport.height) - 1;
  if (s.scissor.enable) {
    x0 = std::max(x0, s.scissor.x);
    y0 = std::max(y0, s.scissor.y);
    x1 = std::min(x1, s.scissor.x + s.scissor.width - 1);
    y1 = std::min(y1, s.scissor.y + s.scissor.height - 1);
  }
  sp.area_x0 = x0;
  sp.area_y0 = y0;
  sp.area_x1 = x1;
  sp.area_y1 = y1;
  sp.cull = s.cull;
  sp.front_face = s.front_face;
  sp.polygon_offset = s.polygon_offset;
  sp.offset_factor = s.offset_factor;
  sp.offset_units = s.offset_units;
  // Wide lines take the nearest whole width, at least 1 (§14.5.2.1).
  sp.line_width = std::max(1, static_cast<int>(std::lround(double(s.line_width))));
  sp.point_size = double(s.point_size);
  sp.stride = stride;
  sp.tiles_x = (fb_width + kTileSize - 1) / kTileSize;
  sp.tiles_y = (fb_height + kTileSize - 1) / kTileSize;
  // Guard band: NDC range whose window coordinates stay within +-kGuardBand pixels,
  // with a margin of a pixel for rounding.
  const double lim = kGuardBand - 1.0;
  sp.gx0 = (-lim - sp.vp_x) * 2.0 / sp.vp_w - 1.0;
  sp.gx1 = (lim - sp.vp_x) * 2.0 / sp.vp_w - 1.0;
  sp.gy0 = (-lim - sp.vp_y) * 2.0 / sp.vp_h - 1.0;
  sp.gy1 = (lim - sp.vp_y) * 2.0 / sp.vp_h - 1.0;
  return sp;
}

void finish_chunk(const SetupParams& sp, Chunk& chunk) { flush_planes(sp, chunk); }

void reset_chunk(Chunk& chunk, int tiles) {
  chunk.tris.clear();
  chunk.pending.n = 0;
  chunk.counters = SetupCounters{};
  if (static_cast<int>(chunk.bins.size()) < tiles) chunk.bins.resize(tiles);
  for (int i = 0; i < tiles; ++i) chunk.bins[i].clear();
}

namespace {

XH_INLINE void project_vertices_body(const float* pt, size_t begin, size_t end, const SetupParams& sp,
                                     WinVertex* win) {
  for (size_t i = begin; i < end; ++i) {
    const float* v = pt + i * sp.stride;
    const Clip c = to_clip(v);
    const unsigned code = finite4(v) ? outcode(c, sp) : kNonFinite;
    // Inside every plane yet w = 0 is the eye point itself: not projectable.
    if (code == 0 && !(c.w > 0.0)) {
      win[i] = WinVertex{0, 0, kNonFinite, 0};
      continue;
    }
    win[i] = code ? WinVertex{0, 0, code, 0} : project(c, sp);
  }
}
XH_FLATTEN void project_vertices_generic(const float* pt, size_t begin, size_t end, const SetupParams& sp,
                                         WinVertex* win) {
  project_vertices_body(pt, begin, end, sp, win);
}
// A 4x4 transpose within each 128-bit block of r[0 .. 3] (vectors of 8 or 16 lanes of 32
// bits): element e of block b of r[m] becomes element m of block b of r[e]. The unpacks of
// 32-bit lanes, then of 64-bit halves (as vector-extension shuffles: GCC 12's unpack
// intrinsics draw -Wuninitialized from inside its header). It turns four records of four
// 32-bit fields per block into four vectors of one field each, and back: the projection's
// clip positions and WinVertex records, the triage's corners.
template <int N>
struct Transpose4Masks {
  // Lane i, at position p of the block that starts at lane q, takes from a (indices below
  // N) or b:
  //   lo32: a[q], b[q], a[q + 1], b[q + 1]   hi32: the same from q + 2
  //   lo64: a[q], a[q + 1], b[q], b[q + 1]   hi64: the same from q + 2
  int32_t lo32[N] = {}, hi32[N] = {}, lo64[N] = {}, hi64[N] = {};
  constexpr Transpose4Masks() {
    for (int i = 0; i < N; ++i) {
      const int q = i & ~3, p = i & 3;
      lo32[i] = (p & 1) * N + q + (p >> 1);
      hi32[i] = lo32[i] + 2;
      lo64[i] = (p >> 1) * N + q + (p & 1);
      hi64[i] = lo64[i] + 2;
    }
  }
};
template <class V>
XH_INLINE void transpose4_blocks(V (&r)[4]) {
  constexpr int N = static_cast<int>(sizeof(V) / 4);
  static_assert(N == 8 || N == 16);
  typedef int32_t I __attribute__((vector_size(sizeof(V))));
  static constexpr Transpose4Masks<N> kMasks{};
  I lo32, hi32, lo64, hi64;
  std::memcpy(&lo32, kMasks.lo32, sizeof(I));
  std::memcpy(&hi32, kMasks.hi32, sizeof(I));
  std::memcpy(&lo64, kMasks.lo64, sizeof(I));
  std::memcpy(&hi64, kMasks.hi64, sizeof(I));
  const V t0 = __builtin_shuffle(r[0], r[1], lo32), t1 = __builtin_shuffle(r[0], r[1], hi32);
  const V t2 = __builtin_shuffle(r[2], r[3], lo32), t3 = __builtin_shuffle(r[2], r[3], hi32);
  r[0] = __builtin_shuffle(t0, t2, lo64);
  r[1] = __builtin_shuffle(t0, t2, hi64);
  r[2] = __builtin_shuffle(t1, t3, lo64);
  r[3] = __builtin_shuffle(t1, t3, hi64);
}

// project's std::clamp(std::floor(t * kSubpixels + 0.5), -lim, lim), in lanes.
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline v8d snap_lanes(v8d t) {
  constexpr double lim = double(kGuardBand) * kSubpixels;
  // The masked forms with a zero source: the plain ones' undefined source draws GCC 12's
  // -Wmaybe-uninitialized from inside its header.
  v8d r = reinterpret_cast<v8d>(_mm512_mask_roundscale_pd(_mm512_setzero_pd(), 0xFF,
                                                          reinterpret_cast<__m512d>(t * double(kSubpixels) + 0.5),
                                                          _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
  r = r < -lim ? v8d{} - lim : r;
  r = lim < r ? v8d{} + lim : r;
  return r;
}
typedef int32_t v8i __attribute__((vector_size(32)));
typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));
// Where the processor has AVX-512 (sp.wide): the same operations on eight vertices at
// once, as the lanes of vectors of doubles, each lane in the scalar body's order (so the
// same bits; x - x == 0 is std::isfinite, roundscale towards -inf is std::floor). f[k]:
// component k of the clip positions; o[m]: the records (X, Y, outcode, 0) of vertices m
// and 4 + m, in its halves. One vertex at a time, projection took 3% of the 1M-triangle
// torus's frame (the generic build's std::floor is a call into libm: x86-64 has no
// rounding instruction before SSE4.1).
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline void project8(const v8f (&f)[4], const SetupParams& sp,
                                                                        v8i (&o)[4]) {
  const double sx = sp.vp_w * 0.5, sy = sp.vp_h * 0.5;
  v8d d[4];
  v8l finite = v8l{} - 1;
  for (int k = 0; k < 4; ++k) {
    finite &= __builtin_convertvector((f[k] - f[k]) == 0.0f, v8l);
    d[k] = __builtin_convertvector(f[k], v8d);
  }
  const v8d x = d[0], y = d[1], z = d[2], w = d[3];
  const v8d dist[kPlanes] = {z + w, w - z, x - sp.gx0 * w, sp.gx1 * w - x, y - sp.gy0 * w, sp.gy1 * w - y};
  v8l code = {};
  for (int p = 0; p < kPlanes; ++p) code |= (dist[p] < 0.0) & (int64_t(1) << p);
  code = finite ? code : v8l{} + int64_t(kNonFinite);
  // Inside every plane yet w = 0 is the eye point itself: not projectable.
  code = (code == 0) & !(w > 0.0) ? v8l{} + int64_t(kNonFinite) : code;
  const v8d xw = sp.vp_x + (x / w + 1.0) * sx, yw = sp.vp_y + (y / w + 1.0) * sy;
  const v8d X = snap_lanes(xw), Y = snap_lanes(yw);
  // Lanes that are not projected (an outcode) hold any value here: 0 below.
  const v8i xi = reinterpret_cast<v8i>(_mm512_mask_cvttpd_epi32(_mm256_setzero_si256(), 0xFF, reinterpret_cast<__m512d>(X)));
  const v8i yi = reinterpret_cast<v8i>(_mm512_mask_cvttpd_epi32(_mm256_setzero_si256(), 0xFF, reinterpret_cast<__m512d>(Y)));
  const v8i ci = __builtin_convertvector(code, v8i);  // outcodes fit 32 bits
  const v8i projected = ci == 0;
  // What `cl ? {0, 0, cl} : {X, Y, 0}` wrote lane by lane, as records.
  o[0] = projected & xi;
  o[1] = projected & yi;
  o[2] = ci;
  o[3] = v8i{};
  transpose4_blocks(o);
}
// The last few vertices go through the scalar body.
__attribute__((target("avx512f,avx512dq,avx512vl"))) XH_FLATTEN void project_vertices_avx512(
    const float* pt, size_t begin, size_t end, const SetupParams& sp, WinVertex* win) {
  const size_t stride = static_cast<size_t>(sp.stride);
  size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    // Each vertex's clip position (x, y, z, w) one 16-byte load; vertex m and 4 + m in the
    // halves of f[m], transposed into f[k] = component k of vertices 0 ... 7. Copied lane by
    // lane through the stack before (32 loads and stores, then reloads the stores could not
    // forward to): 6% of the 1M-triangle torus's frame at 512x512 on one thread.
    v8f f[4];
    for (int m = 0; m < 4; ++m) {
      v4f a, b;
      std::memcpy(&a, pt + (i + m) * stride, sizeof(a));
      std::memcpy(&b, pt + (i + 4 + m) * stride, sizeof(b));
      f[m] = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
    }
    transpose4_blocks(f);
    v8i o[4];
    project8(f, sp, o);
    for (int m = 0; m < 4; ++m) {  // one 16-byte store per record
      const v4i a = __builtin_shufflevector(o[m], o[m], 0, 1, 2, 3), b = __builtin_shufflevector(o[m], o[m], 4, 5, 6, 7);
      std::memcpy(&win[i + m], &a, sizeof(a));
      std::memcpy(&win[i + 4 + m], &b, sizeof(b));
    }
  }
  project_vertices_body(pt, i, end, sp, win);
}
// The vertices ids[0 .. n - 1], their clip positions in the lanes of c[0 .. 3].
__attribute__((target("avx512f,avx512dq,avx512vl"))) XH_FLATTEN void project_lanes_avx512(
    const float (&c)[4][16], const uint32_t* ids, int n, const SetupParams& sp, WinVertex* win) {
  for (int h = 0; h < 2 && 8 * h < n; ++h) {
    v8f f[4];
    for (int k = 0; k < 4; ++k) std::memcpy(&f[k], c[k] + 8 * h, sizeof(v8f));
    v8i o[4];
    project8(f, sp, o);
    for (int m = 0; m < 4; ++m) {
      const v4i a = __builtin_shufflevector(o[m], o[m], 0, 1, 2, 3), b = __builtin_shufflevector(o[m], o[m], 4, 5, 6, 7);
      if (8 * h + m < n) std::memcpy(&win[ids[8 * h + m]], &a, sizeof(a));
      if (8 * h + 4 + m < n) std::memcpy(&win[ids[8 * h + 4 + m]], &b, sizeof(b));
    }
  }
}

}  // namespace

void project_lanes(const float (&clip)[4][16], const uint32_t* ids, int n, const SetupParams& sp, WinVertex* win) {
  project_lanes_avx512(clip, ids, n, sp, win);
}

void project_vertices(const float* pt, size_t begin, size_t end, const SetupParams& sp,
                      WinVertex* win) {
  if (sp.wide) project_vertices_avx512(pt, begin, end, sp, win);
  else project_vertices_generic(pt, begin, end, sp, win);
}

namespace {

// The records a chunk appends were read in the last frame's tile phase by whichever
// worker drew each tile, so their lines are mostly shared with the other core, and a
// store to a shared line waits for the other copy to be invalidated: with the store
// queue full of such stores setup stalled (the teapot at 512x512, 2 threads: 0.51 ms
// against 0.36 in a sitting where the cores' copies cost less). Asking for the lines of
// the record eight ahead (of the slot this triangle's record would take: the batch's
// records are appended together) overlaps those waits; the vector keeps its capacity
// from frame to frame, so those slots are allocated memory.
XH_INLINE void prefetch_record_slot(const Chunk& chunk) {
  if (const size_t ahead = chunk.tris.size() + chunk.pending.n + 8; ahead < chunk.tris.capacity()) {
    const char* p = reinterpret_cast<const char*>(chunk.tris.data() + ahead);
    prefetch_for_write(p);  // the record's two lines
    prefetch_for_write(p + 64);
  }
}

XH_INLINE void setup_triangle_body(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                                   uint32_t r2, uint32_t prim_id, const SetupParams& sp, Chunk& chunk,
                                   bool covered = false) {
  prefetch_record_slot(chunk);
  const uint32_t c0 = win[r0].outcode, c1 = win[r1].outcode, c2 = win[r2].outcode;
  // Non-finite positions have no defined window position: the primitive is dropped, as
  // one entirely outside one plane is.
  if (((c0 | c1 | c2) & kNonFinite) || (c0 & c1 & c2)) {
    ++chunk.counters.clipped_away;
    return;
  }

  const int stride = sp.stride;
  const Source src{{pt + size_t(r0) * stride, pt + size_t(r1) * stride, pt + size_t(r2) * stride},
                   {r0, r1, r2},
                   prim_id};
  if ((c0 | c1 | c2) == 0) {
    setup_piece(win[r0], win[r1], win[r2], src, sp, chunk, covered);
    return;
  }

  const std::array<Clip, 3> p{to_clip(src.pos[0]), to_clip(src.pos[1]), to_clip(src.pos[2])};
  // Sutherland-Hodgman against the planes some vertex is outside of, in a fixed order.
  // Only positions are clipped: attributes come from the planes of the whole triangle.
  Clip buf[2][kMaxPolygon];
  int n = 3;
  for (int i = 0; i < 3; ++i) buf[0][i] = p[i];
  int cur = 0;
  const unsigned planes = c0 | c1 | c2;
  for (int pl = 0; pl < kPlanes && n >= 3; ++pl) {
    if (!(planes & (1u << pl))) continue;
    const Clip* in = buf[cur];
    Clip* out = buf[cur ^ 1];
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Clip& a = in[i];
      const Clip& b = in[(i + 1) % n];
      const double da = plane_distance(pl, a, sp);
      const double db = plane_distance(pl, b, sp);
      if (da >= 0.0) out[m++] = a;
      if ((da >= 0.0) != (db >= 0.0)) out[m++] = da >= 0.0 ? intersect(a, b, da, db) : intersect(b, a, db, da);
    }
    n = m;
    cur ^= 1;
  }
  WinVertex w[kMaxPolygon];
  for (int i = 0; i < n; ++i) {
    if (!(buf[cur][i].w > 0.0)) n = 0;  // only the eye point itself can get here
    else w[i] = project(buf[cur][i], sp);
  }
  if (n < 3) {
    ++chunk.counters.clipped_away;
    return;
  }
  ++chunk.counters.clipped;
  // The clipped polygon is convex: a fan from its first vertex.
  for (int i = 1; i + 1 < n; ++i) {
    setup_piece(w[0], w[i], w[i + 1], src, sp, chunk);
  }
}

XH_FLATTEN void setup_triangle_generic(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                                       uint32_t r2, uint32_t prim_id, const SetupParams& sp, Chunk& chunk) {
  setup_triangle_body(pt, win, r0, r1, r2, prim_id, sp, chunk);
}
// The same scalar operations compiled for AVX-512 where the renderer uses it (sp.wide),
// with all of setup but the plane batches inlined: setup of the 1M-triangle torus at
// 1080p on 2 threads took 14.3 ms so, 15.7 ms generic (the profile does not single out
// one cause; the records' and batches' copies are 64-byte moves there, not 16-byte).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void setup_triangle_avx512(
    const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1, uint32_t r2, uint32_t prim_id,
    const SetupParams& sp, Chunk& chunk, bool covered = false) {
  setup_triangle_body(pt, win, r0, r1, r2, prim_id, sp, chunk, covered);
}

}  // namespace

void setup_triangle(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                    uint32_t r2, uint32_t prim_id, const SetupParams& sp, Chunk& chunk) {
  if (sp.wide) setup_triangle_avx512(pt, win, r0, r1, r2, prim_id, sp, chunk);
  else setup_triangle_generic(pt, win, r0, r1, r2, prim_id, sp, chunk);
}

namespace {

// A vector compare's lanes as bits.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline uint32_t bits(simd_detail::v16i m) {
  return static_cast<uint32_t>(_mm512_movepi32_mask(reinterpret_cast<__m512i>(m)));
}

// What the triage worked out for the kept triangles of a group that lie inside every clip
// plane (bits `inside`): setup_piece's edges, box and facing, lane by lane.
struct TriagedLanes {
  uint32_t inside = 0, front = 0;
  alignas(64) int32_t A[3][kSetupGroup], B[3][kSetupGroup];
  alignas(64) int64_t C[3][kSetupGroup];
  alignas(64) int32_t x0[kSetupGroup], y0[kSetupGroup], x1[kSetupGroup], y1[kSetupGroup];
};

// Which triangles of a group setup_triangle must see, as bits: the others are dropped
// here, sixteen at a time in the lanes of vectors, and counted as setup_piece would count
// them. Only triangles inside every clip plane are decided here, and only with the same
// exact integer tests as setup_piece, in its order: zero area (empty), facing (culled), a
// box between pixel centres or outside the render area (empty), and a box of up to 4 x 4
// centres none of which is inside (empty). `known`: kept triangles whose centres were
// tested here, so setup_piece skips that test. The 1M-triangle torus on one thread: setup
// 27.4 -> 22.5 ms at 1080p (54% of its triangles culled here, 12% empty), 20.5 -> 14.1 ms
// at 512x512 (87% dropped).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) uint32_t triage_avx512(const WinVertex* win,
                                                                                     const TriangleGroup& g,
                                                                                     const SetupParams& sp,
                                                                                     SetupCounters& counters,
                                                                                     uint32_t& known,
                                                                                     TriagedLanes& out) {
  using simd_detail::v16i;
  typedef uint32_t v16u __attribute__((vector_size(64)));
  const uint32_t all = g.n >= kSetupGroup ? 0xFFFFu : (1u << g.n) - 1u;
  // A group of fewer than 16 (a chunk's last) reads its first corners in the lanes past
  // its end, from a copy: the full groups' loads take no test each.
  const uint32_t(*corner)[kSetupGroup] = g.r;
  alignas(64) uint32_t padded[3][kSetupGroup];
  if (g.n < kSetupGroup) {
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < kSetupGroup; ++i) padded[k][i] = g.r[k][i < g.n ? i : 0];
    }
    corner = padded;
  }
  // The corners' window positions and outcodes: each corner's record (X, Y, outcode,
  // unused) one 16-byte load, four of them to a register (corner 4b + m of the group in
  // 128-bit block b of register m), then a 4x4 transpose within the blocks gives X, Y and
  // the outcode of corners 0 ... 15 in lane order. AVX-512 gathers of the same took 6 ns
  // each on the Zen 5 machines we measure on, nine per group; copying them lane by lane
  // through the stack (144 loads and stores, then reloads that the stores cannot forward
  // to) was 40% of the triage on the 1M-triangle torus at 512x512.
  v16i X[3], Y[3], code = {};
  for (int k = 0; k < 3; ++k) {
    v16i r[4];
    for (int m = 0; m < 4; ++m) {
      v4i q[4];
      for (int b = 0; b < 4; ++b) std::memcpy(&q[b], &win[corner[k][4 * b + m]], sizeof(v4i));
      const v8i lo = __builtin_shufflevector(q[0], q[1], 0, 1, 2, 3, 4, 5, 6, 7);
      const v8i hi = __builtin_shufflevector(q[2], q[3], 0, 1, 2, 3, 4, 5, 6, 7);
      r[m] = __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    }
    transpose4_blocks(r);  // X, Y, outcode, unused
    X[k] = r[0];
    Y[k] = r[1];
    code |= r[2];
  }
  const uint32_t inside = all & bits(code == 0);
  // Twice the signed area, as setup_piece computes it in 64-bit integers: each product
  // of coordinate differences (|d| < 2^25) is exact in double, and so is their difference.
  const v16i e1x = X[1] - X[0], e1y = Y[1] - Y[0], e2x = X[2] - X[0], e2y = Y[2] - Y[0];
  uint32_t ccw = 0, zero = 0;
  // Lanes 8h ... 8h + 7 of v.
  const auto half8 = [](v16i v, int h) -> v8i {
    return h ? __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15)
             : __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7);
  };
  for (int h = 0; h < 2; ++h) {
    const auto half = [&](v16i v) { return __builtin_convertvector(half8(v, h), v8d); };
    const v8d area2 = half(e1x) * half(e2y) - half(e2x) * half(e1y);
    ccw |= static_cast<uint32_t>(_mm512_cmp_pd_mask(reinterpret_cast<__m512d>(area2), _mm512_setzero_pd(), _CMP_GT_OQ)) << 8 * h;
    zero |= static_cast<uint32_t>(_mm512_cmp_pd_mask(reinterpret_cast<__m512d>(area2), _mm512_setzero_pd(), _CMP_EQ_OQ)) << 8 * h;
  }
  const uint32_t front = sp.front_face == FrontFace::ccw ? ccw : ~ccw & 0xFFFFu;
  const uint32_t culled = sp.cull == CullFace::front_and_back ? 0xFFFFu
                          : sp.cull == CullFace::front        ? front
                          : sp.cull == CullFace::back         ? ~front & 0xFFFFu
                                                              : 0u;
  // The box of pixel centres, as setup_piece's floor divisions by 256 (shifts here).
  const auto vmin = [](v16i a, v16i b) { return a < b ? a : b; };
  const auto vmax = [](v16i a, v16i b) { return a < b ? b : a; };
  const v16i minX = vmin(vmin(X[0], X[1]), X[2]), maxX = vmax(vmax(X[0], X[1]), X[2]);
  const v16i minY = vmin(vmin(Y[0], Y[1]), Y[2]), maxY = vmax(vmax(Y[0], Y[1]), Y[2]);
  constexpr int half = kSubpixels / 2;
  const v16i x0 = vmax((minX + (kSubpixels - 1 - half)) >> kSubpixelBits, v16i{} + sp.area_x0);
  const v16i x1 = vmin((maxX - half) >> kSubpixelBits, v16i{} + sp.area_x1);
  const v16i y0 = vmax((minY + (kSubpixels - 1 - half)) >> kSubpixelBits, v16i{} + sp.area_y0);
  const v16i y1 = vmin((maxY - half) >> kSubpixelBits, v16i{} + sp.area_y1);
  const uint32_t box_empty = bits((x0 > x1) | (y0 > y1));
  // Boxes of at most 4 x 4 centres, of triangles at most 16 pixels across (so that every
  // edge value below fits 32 bits: |A|, |B|, |offsets| < 2^12): their centres are tested
  // here with the tile's edge functions. Larger ones, and those of up to 16 centres in
  // another shape, are tested by setup_piece.
  const v16i nx = x1 - x0, ny = y1 - y0;  // one less than the centres across
  const v16i reach = v16i{} + 16 * kSubpixels;
  const uint32_t testable = bits((nx < 4) & (ny < 4) & (maxX - minX < reach) & (maxY - minY < reach));
  const uint32_t candidates = inside & ~zero & ~culled & ~box_empty & testable;
  // Counter-clockwise corners a, b, c; edge k runs from corner k + 1 to corner k + 2.
  const v16i ccwm = reinterpret_cast<v16i>(_mm512_movm_epi32(static_cast<__mmask16>(ccw)));
  const v16i bX = ccwm ? X[1] : X[2], bY = ccwm ? Y[1] : Y[2];
  const v16i cX = ccwm ? X[2] : X[1], cY = ccwm ? Y[2] : Y[1];
  const v16i iX[3] = {bX, cX, X[0]}, iY[3] = {bY, cY, Y[0]};
  const v16i jX[3] = {cX, X[0], bX}, jY[3] = {cY, Y[0], bY};
  // Edge k's direction, and the top-left rule as in setup_piece: off a left or top edge E
  // must be >= 1. Unsigned differences: lanes that are not kept may hold any value.
  v16i dx[3], dy[3], bias[3];
  for (int k = 0; k < 3; ++k) {
    dx[k] = reinterpret_cast<v16i>(reinterpret_cast<v16u>(jX[k]) - reinterpret_cast<v16u>(iX[k]));
    dy[k] = reinterpret_cast<v16i>(reinterpret_cast<v16u>(jY[k]) - reinterpret_cast<v16u>(iY[k]));
    bias[k] = ((dy[k] < 0) | ((dy[k] == 0) & (dx[k] < 0))) + 1;  // 0 or 1
  }
  // The kept lanes inside every plane: setup_piece's edges (A = -dy, B = dx, C with the
  // bias: exact, in 64 bits) and box, for setup_triaged.
  out.inside = inside & ~zero & ~culled & ~box_empty;
  if (out.inside) {
    for (int k = 0; k < 3; ++k) {
      const v16i A = reinterpret_cast<v16i>(v16u{} - reinterpret_cast<v16u>(dy[k])), B = dx[k];
      std::memcpy(out.A[k], &A, sizeof(A));
      std::memcpy(out.B[k], &B, sizeof(B));
      for (int h = 0; h < 2; ++h) {
        const auto widen = [&](v16i v) { return __builtin_convertvector(half8(v, h), v8l); };
        const v8l C = -(widen(A) * widen(iX[k]) + widen(B) * widen(iY[k])) - widen(bias[k]);
        std::memcpy(out.C[k] + 8 * h, &C, sizeof(C));
      }
    }
    std::memcpy(out.x0, &x0, sizeof(x0));
    std::memcpy(out.y0, &y0, sizeof(y0));
    std::memcpy(out.x1, &x1, sizeof(x1));
    std::memcpy(out.y1, &y1, sizeof(y1));
    out.front = front;
  }
  uint32_t covered = 0;
  if (candidates) {
    const v16i sx0 = x0 * kSubpixels + half, sy0 = y0 * kSubpixels + half;
    v16u e[3], stepx[3], stepy[3];
    for (int k = 0; k < 3; ++k) {
      // E_k(s) = A (sx - iX) + B (sy - iY) - bias with A = -dy, B = dx: setup_piece's
      // A sx + B sy + C, rearranged (exact integers). Unsigned: lanes that are not
      // candidates may hold any value.
      const v16u ux = reinterpret_cast<v16u>(dx[k]), uy = reinterpret_cast<v16u>(dy[k]);
      e[k] = ux * reinterpret_cast<v16u>(sy0 - iY[k]) - uy * reinterpret_cast<v16u>(sx0 - iX[k]) -
             reinterpret_cast<v16u>(bias[k]);
      stepx[k] = (v16u{} - uy) * kSubpixels;
      stepy[k] = ux * kSubpixels;
    }
    for (int j = 0; j < 4; ++j) {
      v16u row[3] = {e[0], e[1], e[2]};
      for (int i = 0; i < 4; ++i) {
        const v16i in = reinterpret_cast<v16i>(row[0] | row[1] | row[2]) >= 0;  // every edge >= 0
        covered |= bits(in & (nx >= i) & (ny >= j));
        for (int k = 0; k < 3; ++k) row[k] += stepx[k];
      }
      for (int k = 0; k < 3; ++k) e[k] += stepy[k];
    }
  }
  const uint32_t empty = inside & (zero | (~culled & (box_empty | (testable & ~covered))));
  const uint32_t cull = inside & ~zero & culled;
  known = candidates & covered;  // these cover a centre: setup_piece need not test again
  counters.empty += static_cast<uint64_t>(__builtin_popcount(empty));
  counters.culled += static_cast<uint64_t>(__builtin_popcount(cull));
  return all & ~(empty | cull);
}

// setup_triangle of kept lane i of a triaged group (TriagedLanes), from the triage's edges,
// box and facing instead of setup_piece's scalar copy of them: the same record, the rest
// of setup (finish_piece) shared. The 1M-triangle torus keeps 345k triangles a frame at
// 1080p, nearly all of them inside every plane.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void setup_triaged(
    const float* pt, const TriangleGroup& g, int i, const TriagedLanes& lanes, const SetupParams& sp, Chunk& chunk,
    bool covered) {
  prefetch_record_slot(chunk);
  const size_t stride = static_cast<size_t>(sp.stride);
  const uint32_t r0 = g.r[0][i], r1 = g.r[1][i], r2 = g.r[2][i];
  const Source src{{pt + r0 * stride, pt + r1 * stride, pt + r2 * stride}, {r0, r1, r2}, g.id[i]};
  SetupTri& t = chunk.pending.tri[chunk.pending.n];
  t.kind = PrimKind::triangle;
  t.set_box(lanes.x0[i], lanes.y0[i], lanes.x1[i], lanes.y1[i]);
  for (int k = 0; k < 3; ++k) {
    t.A[k] = lanes.A[k][i];
    t.B[k] = lanes.B[k][i];
    t.C[k] = lanes.C[k][i];
  }
  t.front = (lanes.front >> i & 1u) != 0;
  finish_piece(t, src, sp, chunk, covered);
}

}  // namespace

void setup_triangles(const float* pt, const WinVertex* win, const TriangleGroup& g, const SetupParams& sp,
                     Chunk& chunk) {
  if (!sp.wide) {
    for (int i = 0; i < g.n; ++i) setup_triangle_generic(pt, win, g.r[0][i], g.r[1][i], g.r[2][i], g.id[i], sp, chunk);
    return;
  }
  uint32_t known = 0;
  TriagedLanes lanes;
  const uint32_t kept = triage_avx512(win, g, sp, chunk.counters, known, lanes);
  for (uint32_t m = kept; m; m &= m - 1) {
    const int i = __builtin_ctz(m);
    if (lanes.inside >> i & 1u) setup_triaged(pt, g, i, lanes, sp, chunk, known >> i & 1u);
    else setup_triangle_avx512(pt, win, g.r[0][i], g.r[1][i], g.r[2][i], g.id[i], sp, chunk, known >> i & 1u);
  }
}


namespace {

// Window depth of NDC z (GL 4.5 §13.6.1).
inline double window_z(double ndc_z, const SetupParams& sp) {
  return ndc_z * ((sp.depth_far - sp.depth_near) * 0.5) + (sp.depth_near + sp.depth_far) * 0.5;
}

// Pixel centres X * 256 + 128 inside [lo, hi] (sub-pixel units): first and last pixel.
inline int32_t first_centre(int64_t lo) { return static_cast<int32_t>(floor_div(lo - kSubpixels / 2 + kSubpixels - 1, kSubpixels)); }
inline int32_t last_centre(int64_t hi) { return static_cast<int32_t>(floor_div(hi - kSubpixels / 2, kSubpixels)); }

}  // namespace

namespace {

// n + a e + b e^2 for an infinitesimal e > 0: GL's perturbation of line endpoints.
struct Perturbed {
  int64_t n = 0, a = 0, b = 0;
};

// Sign of (p / m) - (q / k) for m, k > 0, lexicographically over the orders of e.
int compare(const Perturbed& p, int64_t m, const Perturbed& q, int64_t k) {
  const int64_t d0 = p.n * k - q.n * m;
  if (d0 != 0) return d0 < 0 ? -1 : 1;
  const int64_t d1 = p.a * k - q.a * m;
  if (d1 != 0) return d1 < 0 ? -1 : 1;
  const int64_t d2 = p.b * k - q.b * m;
  return d2 < 0 ? -1 : d2 > 0 ? 1 : 0;
}

int sign(const Perturbed& p) { return p.n != 0 ? (p.n < 0 ? -1 : 1) : p.a != 0 ? (p.a < 0 ? -1 : 1) : (p.b < 0 ? -1 : p.b > 0); }

}  // namespace

bool diamond_exit(const SetupTri& t, int64_t xc, int64_t yc) {
  // Inside the open diamond: s1 (x - xc) + s2 (y - yc) < 1/2 for all four sign pairs, with
  // (x, y) = a + t d. Each is c + t e < H: an upper bound on t where e > 0, a lower one
  // where e < 0. Bounds are fractions n / m with m > 0, compared by cross-multiplying
  // (|n|, |m| < 2^27: the products fit 64 bits).
  //
  // GL 4.5 §14.5.1 settles a segment through a diamond's corner or along its edge by
  // perturbing both endpoints by (-e, -e^2), e infinitesimal: the constraint becomes
  // t e < H - c + s1 e + s2 e^2, and every bound carries those orders of e. Without it a
  // vertical line exactly on a pixel boundary touches only diamond corners and produces
  // no fragment at all.
  constexpr int64_t H = kSubpixels / 2;
  Perturbed lo, hi;
  int64_t lo_m = 0, hi_m = 0;
  bool have_lo = false, have_hi = false;
  for (int s1 = -1; s1 <= 1; s1 += 2) {
    for (int s2 = -1; s2 <= 1; s2 += 2) {
      const int64_t c = s1 * (t.lx - xc) + s2 * (t.ly - yc);
      const int64_t e = s1 * int64_t(t.ldx) + s2 * int64_t(t.ldy);
      const Perturbed n{H - c, s1, s2};  // t e < n
      if (e == 0) {
        if (sign(n) <= 0) return false;
      } else if (e > 0) {
        if (!have_hi || compare(n, e, hi, hi_m) < 0) { hi = n; hi_m = e; have_hi = true; }
      } else {
        const Perturbed ln{-n.n, -n.a, -n.b};  // t > ln / lm
        const int64_t lm = -e;
        if (!have_lo || compare(ln, lm, lo, lo_m) > 0) { lo = ln; lo_m = lm; have_lo = true; }
      }
    }
  }
  if (!have_lo || !have_hi) return false;  // only a zero-length segment: never set up
  // The segment enters and leaves the interior (lo < hi), and leaves it within the
  // segment: 0 < hi <= 1 (an end point inside the diamond does not exit it).
  return compare(lo, lo_m, hi, hi_m) < 0 && sign(hi) > 0 && compare(hi, hi_m, Perturbed{1, 0, 0}, 1) <= 0;
}

void setup_line(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                uint32_t prim_id, const SetupParams& sp, Chunk& chunk) {
  const uint32_t c0 = win[r0].outcode, c1 = win[r1].outcode;
  if (((c0 | c1) & kNonFinite) || (c0 & c1)) {
    ++chunk.counters.clipped_away;
    return;
  }
  const int stride = sp.stride;
  const Clip A = to_clip(pt + size_t(r0) * stride), B = to_clip(pt + size_t(r1) * stride);
  // Liang-Barsky against the planes an endpoint is outside of: the visible part is
  // s in [s0, s1] of A + s (B - A), in clip space (GL 4.5 §13.5).
  double s0 = 0.0, s1 = 1.0;
  const unsigned planes = c0 | c1;
  for (int p = 0; p < kPlanes; ++p) {
    if (!(planes & (1u << p))) continue;
    const double da = plane_distance(p, A, sp), db = plane_distance(p, B, sp);
    if (da < 0.0 && db < 0.0) {
      ++chunk.counters.clipped_away;
      return;
    }
    if (da < 0.0) s0 = std::max(s0, da / (da - db));
    else if (db < 0.0) s1 = std::min(s1, da / (da - db));
  }
  if (!(s0 < s1)) {
    ++chunk.counters.clipped_away;
    return;
  }
  if (planes) ++chunk.counters.clipped;
  auto at = [&](double s) {
    return Clip{A.x + s * (B.x - A.x), A.y + s * (B.y - A.y), A.z + s * (B.z - A.z), A.w + s * (B.w - A.w)};
  };
  const Clip P0 = s0 > 0.0 ? at(s0) : A, P1 = s1 < 1.0 ? at(s1) : B;
  if (!(P0.w > 0.0 && P1.w > 0.0)) {
    ++chunk.counters.clipped_away;
    return;
  }
  const WinVertex W0 = s0 > 0.0 ? project(P0, sp) : win[r0];
  const WinVertex W1 = s1 < 1.0 ? project(P1, sp) : win[r1];
  SetupTri t;
  t.kind = PrimKind::line;
  t.lx = W0.X;
  t.ly = W0.Y;
  t.ldx = W1.X - W0.X;
  t.ldy = W1.Y - W0.Y;
  if (t.ldx == 0 && t.ldy == 0) {  // no segment left to exit a diamond
    ++chunk.counters.empty;
    return;
  }
  t.xmajor = std::abs(t.ldx) >= std::abs(t.ldy);
  t.lwidth = sp.line_width;
  // Box: the endpoints' pixels, widened across the line by half the width, plus one.
  const int64_t pad = (int64_t(t.lwidth) / 2 + 1) * kSubpixels;
  const int64_t padx = t.xmajor ? kSubpixels : pad, pady = t.xmajor ? pad : kSubpixels;
  const int32_t x0 = std::max<int32_t>(first_centre(std::min(W0.X, W1.X) - padx), sp.area_x0);
  const int32_t x1 = std::min<int32_t>(last_centre(std::max(W0.X, W1.X) + padx), sp.area_x1);
  const int32_t y0 = std::max<int32_t>(first_centre(std::min(W0.Y, W1.Y) - pady), sp.area_y0);
  const int32_t y1 = std::min<int32_t>(last_centre(std::max(W0.Y, W1.Y) + pady), sp.area_y1);
  if (x0 > x1 || y0 > y1) {
    ++chunk.counters.empty;
    return;
  }
  t.set_box(x0, y0, x1, y1);

  // Planes of t' along the visible segment (eq. 14.2), then of 1/w, of s / w (so that
  // s = a1 / q is B's perspective-correct weight, eq. 14.3) and of window depth.
  const double ox = t.ox(), oy = t.oy();
  const double px = W0.X / double(kSubpixels), py = W0.Y / double(kSubpixels);
  const double ex = t.ldx / double(kSubpixels), ey = t.ldy / double(kSubpixels);
  const double l2 = ex * ex + ey * ey;
  const double tp[3] = {((ox - px) * ex + (oy - py) * ey) / l2, ex / l2, ey / l2};
  const double iw0 = 1.0 / P0.w, iw1 = 1.0 / P1.w;
  const double z0 = window_z(P0.z / P0.w, sp), z1 = window_z(P1.z / P1.w, sp);
  for (int k = 0; k < 3; ++k) {
    const double base = k == 0 ? 1.0 : 0.0;
    t.q[k] = static_cast<float>(base * iw0 + tp[k] * (iw1 - iw0));
    t.a1[k] = static_cast<float>(base * s0 * iw0 + tp[k] * (s1 * iw1 - s0 * iw0));
    t.a2[k] = 0.0f;
    t.z[k] = static_cast<float>(base * z0 + tp[k] * (z1 - z0));
  }
  t.v[0] = r0;
  t.v[1] = t.v[2] = r1;  // the last vertex provokes
  t.prim_id = prim_id;
  t.front = true;

  // Tiles farther from the line than its half width (plus a pixel) are skipped.
  const int64_t reach = (int64_t(t.lwidth) / 2 + 2) * kSubpixels * std::max(std::abs(t.ldx), std::abs(t.ldy));
  bin(t, sp, chunk, [&](int tx, int ty) {
    int64_t lo = INT64_MAX, hi = INT64_MIN;
    for (int c = 0; c < 4; ++c) {
      const int64_t x = int64_t(tx * kTileSize + (c & 1) * kTileSize) * kSubpixels;
      const int64_t y = int64_t(ty * kTileSize + (c >> 1) * kTileSize) * kSubpixels;
      const int64_t e = -int64_t(t.ldy) * (x - t.lx) + int64_t(t.ldx) * (y - t.ly);
      lo = std::min(lo, e);
      hi = std::max(hi, e);
    }
    return lo <= reach && hi >= -reach;
  });
}

void setup_point(const float* pt, const WinVertex* win, uint32_t r, uint32_t prim_id,
                 const SetupParams& sp, Chunk& chunk) {
  const Clip P = to_clip(pt + size_t(r) * sp.stride);
  // Points are clipped by their vertex against the view volume itself (§13.5).
  if ((win[r].outcode & kNonFinite) || !(P.w > 0.0) || std::abs(P.x) > P.w || std::abs(P.y) > P.w ||
      std::abs(P.z) > P.w) {
    ++chunk.counters.clipped_away;
    return;
  }
  const WinVertex W = win[r];
  // Centres c with X - s/2 <= c < X + s/2, c = 256 i + 128, all doubled to stay integer.
  const int64_t s = std::llround(sp.point_size * kSubpixels);
  auto ceil_div = [](int64_t a, int64_t b) { return -floor_div(-a, b); };
  SetupTri t;
  t.kind = PrimKind::point;
  const int64_t x0 = std::max<int64_t>(ceil_div(2 * int64_t(W.X) - s - kSubpixels, 2 * kSubpixels), sp.area_x0);
  const int64_t x1 = std::min<int64_t>(ceil_div(2 * int64_t(W.X) + s - kSubpixels, 2 * kSubpixels) - 1, sp.area_x1);
  const int64_t y0 = std::max<int64_t>(ceil_div(2 * int64_t(W.Y) - s - kSubpixels, 2 * kSubpixels), sp.area_y0);
  const int64_t y1 = std::min<int64_t>(ceil_div(2 * int64_t(W.Y) + s - kSubpixels, 2 * kSubpixels) - 1, sp.area_y1);
  if (x0 > x1 || y0 > y1) {
    ++chunk.counters.empty;
    return;
  }
  t.set_box(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1), static_cast<int>(y1));
  for (int k = 0; k < 3; ++k) {
    const double base = k == 0 ? 1.0 : 0.0;
    t.q[k] = static_cast<float>(base / P.w);
    t.a1[k] = t.a2[k] = 0.0f;
    t.z[k] = static_cast<float>(base * window_z(P.z / P.w, sp));
  }
  t.v[0] = t.v[1] = t.v[2] = r;
  t.prim_id = prim_id;
  t.front = true;
  bin(t, sp, chunk, [](int, int) { return true; });
}

}  // namespace xh
