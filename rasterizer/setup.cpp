// Clipping, projection, snapping, culling, triangle setup and binning (see setup.h).
#include "rasterizer/setup.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace xh {

namespace {

constexpr int kPlanes = 6;  // near, far, x-min, x-max, y-min, y-max
constexpr int kMaxPolygon = 3 + kPlanes;

// Signed distance of a clip-space point to plane p: inside where >= 0 (GL 4.5 §13.5:
// -w <= z <= w; x and y against the guard band, not the view volume, so that most
// triangles that leave the viewport need no clipping at all).
inline double plane_distance(int p, const float* v, const SetupParams& sp) {
  const double x = double(v[0]), y = double(v[1]), z = double(v[2]), w = double(v[3]);
  switch (p) {
    case 0: return z + w;
    case 1: return w - z;
    case 2: return x - sp.gx0 * w;
    case 3: return sp.gx1 * w - x;
    case 4: return y - sp.gy0 * w;
    default: return sp.gy1 * w - y;
  }
}

inline unsigned outcode(const float* v, const SetupParams& sp) {
  unsigned c = 0;
  for (int p = 0; p < kPlanes; ++p) c |= (plane_distance(p, v, sp) < 0.0 ? 1u : 0u) << p;
  return c;
}

inline bool finite4(const float* v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]);
}

// A polygon vertex during clipping: its floats and its ref (original vertices keep
// theirs, so unclipped corners still point at the post-transform buffer).
struct PolyVertex {
  const float* data;
  uint32_t ref;  // kClippedVertex marks a vertex made here, in the scratch buffer
};

// The point where edge (in -> out) meets the plane: always computed from the inside
// vertex towards the outside one, so that two triangles sharing the edge get the same
// bits whichever way round they list it (no cracks along clipped shared edges).
void intersect(const float* in, const float* out, double din, double dout, const SetupParams& sp,
               float* dst) {
  const double t = din / (din - dout);
  for (int i = 0; i < 4; ++i) dst[i] = static_cast<float>(double(in[i]) + t * (double(out[i]) - double(in[i])));
  // Noperspective varyings are linear in window space: their parameter along the edge
  // is s = t w_out / w(t), not t (GL 4.5 §13.5.1).
  const double w_t = double(in[3]) + t * (double(out[3]) - double(in[3]));
  const double s = w_t != 0.0 ? t * double(out[3]) / w_t : t;
  for (int i = 4; i < sp.stride; ++i) {
    const double k = sp.interp[i - 4] == Interp::noperspective ? s : t;
    dst[i] = static_cast<float>(double(in[i]) + k * (double(out[i]) - double(in[i])));
  }
}

// A projected vertex of a triangle being set up, with its ref.
struct SetupVertex {
  WinVertex w;
  uint32_t ref;
};

inline int64_t floor_div(int64_t a, int64_t b) {
  int64_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

WinVertex project(const float* v, const SetupParams& sp) {
  const double w = double(v[3]);
  const double nx = double(v[0]) / w, ny = double(v[1]) / w, nz = double(v[2]) / w;
  // Viewport transform (GL 4.5 §13.6.1).
  const double xw = sp.vp_x + (nx + 1.0) * (sp.vp_w * 0.5);
  const double yw = sp.vp_y + (ny + 1.0) * (sp.vp_h * 0.5);
  const double zw = nz * ((sp.depth_far - sp.depth_near) * 0.5) + (sp.depth_near + sp.depth_far) * 0.5;
  constexpr double lim = double(kGuardBand) * kSubpixels;
  WinVertex r;
  r.outcode = 0;
  if (!(w > 0.0) || !std::isfinite(xw) || !std::isfinite(yw) || !std::isfinite(zw)) {
    r.X = r.Y = 0;  // outside the near plane: never used unclipped
    r.z = 0.0f;
    r.q = 0.0f;
    return r;
  }
  r.X = static_cast<int32_t>(std::clamp(std::floor(xw * kSubpixels + 0.5), -lim, lim));
  r.Y = static_cast<int32_t>(std::clamp(std::floor(yw * kSubpixels + 0.5), -lim, lim));
  r.z = static_cast<float>(zw);
  r.q = static_cast<float>(1.0 / w);
  return r;
}

void setup_window_triangle(SetupVertex sa, SetupVertex sb, SetupVertex sc, uint32_t provoking,
                           uint32_t prim_id, const SetupParams& sp, Chunk& chunk) {
  const WinVertex& a = sa.w;
  WinVertex b = sb.w, c = sc.w;
  int64_t area2 = int64_t(b.X - a.X) * (c.Y - a.Y) - int64_t(c.X - a.X) * (b.Y - a.Y);
  if (area2 == 0) return;  // zero area: no sample can be inside
  const bool ccw = area2 > 0;
  // Facing from the sign of the window-space area (GL 4.5 §14.6.1, eq. 14.8).
  const bool front = ccw == (sp.front_face == FrontFace::ccw);
  if (sp.cull == CullFace::front_and_back) return;
  if (sp.cull == CullFace::front && front) return;
  if (sp.cull == CullFace::back && !front) return;
  if (!ccw) {
    std::swap(b, c);
    std::swap(sb.ref, sc.ref);
    area2 = -area2;
  }
  const WinVertex* v[3] = {&a, &b, &c};
  const uint32_t refs[3] = {sa.ref, sb.ref, sc.ref};

  SetupTri t;
  int32_t minX = std::min({a.X, b.X, c.X}), maxX = std::max({a.X, b.X, c.X});
  int32_t minY = std::min({a.Y, b.Y, c.Y}), maxY = std::max({a.Y, b.Y, c.Y});
  // Pixel centres X*256 + 128 inside the box.
  t.x0 = static_cast<int32_t>(std::max<int64_t>(floor_div(minX - kSubpixels / 2 + kSubpixels - 1, kSubpixels), sp.area_x0));
  t.x1 = static_cast<int32_t>(std::min<int64_t>(floor_div(maxX - kSubpixels / 2, kSubpixels), sp.area_x1));
  t.y0 = static_cast<int32_t>(std::max<int64_t>(floor_div(minY - kSubpixels / 2 + kSubpixels - 1, kSubpixels), sp.area_y0));
  t.y1 = static_cast<int32_t>(std::min<int64_t>(floor_div(maxY - kSubpixels / 2, kSubpixels), sp.area_y1));
  if (t.x0 > t.x1 || t.y0 > t.y1) return;  // between pixel centres, or outside the area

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

  const double inv = 1.0 / kSubpixels;
  const double inv_D = 1.0 / (double(area2) * inv * inv);
  const double x10 = (b.X - a.X) * inv, y10 = (b.Y - a.Y) * inv;
  const double x20 = (c.X - a.X) * inv, y20 = (c.Y - a.Y) * inv;
  const double l1a = y20 * inv_D, l1b = -x20 * inv_D, l2a = -y10 * inv_D, l2b = x10 * inv_D;
  t.ox = static_cast<float>(a.X * inv);
  t.oy = static_cast<float>(a.Y * inv);
  t.l1a = static_cast<float>(l1a);
  t.l1b = static_cast<float>(l1b);
  t.l2a = static_cast<float>(l2a);
  t.l2b = static_cast<float>(l2b);
  const double dz1 = double(b.z) - double(a.z), dz2 = double(c.z) - double(a.z);
  const double dzdx = l1a * dz1 + l2a * dz2, dzdy = l1b * dz1 + l2b * dz2;
  double z0 = a.z;
  if (sp.polygon_offset) {
    // GL 4.5 §14.6.5: o = m * factor + r * units, m the maximum depth slope, r the
    // smallest resolvable difference; for a float depth buffer r = 2^(e - 23) with e the
    // exponent of the primitive's largest depth.
    const double m = std::max(std::abs(dzdx), std::abs(dzdy));
    const double zmax = std::max({std::abs(double(a.z)), std::abs(double(b.z)), std::abs(double(c.z))});
    int e = 0;
    std::frexp(zmax, &e);  // zmax = f 2^e, f in [0.5, 1): IEEE exponent is e - 1
    const double r = zmax > 0.0 ? std::ldexp(1.0, e - 1 - 23) : std::ldexp(1.0, -149);
    z0 += m * double(sp.offset_factor) + r * double(sp.offset_units);
  }
  t.z0 = static_cast<float>(z0);
  t.dzdx = static_cast<float>(dzdx);
  t.dzdy = static_cast<float>(dzdy);
  for (int k = 0; k < 3; ++k) {
    t.q[k] = v[k]->q;
    t.v[k] = refs[k];
  }
  t.provoking = provoking;
  t.prim_id = prim_id;
  t.front = front;

  const uint32_t index = static_cast<uint32_t>(chunk.tris.size());
  chunk.tris.push_back(t);
  const int tx0 = t.x0 / kTileSize, tx1 = t.x1 / kTileSize;
  const int ty0 = t.y0 / kTileSize, ty1 = t.y1 / kTileSize;
  const bool one_tile = tx0 == tx1 && ty0 == ty1;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) {
      if (!one_tile) {
        // Skip tiles the triangle's bounding box touches but the triangle does not: an
        // edge whose best sample of the tile is still outside rejects the tile.
        const int64_t sx0 = int64_t(std::max(tx * kTileSize, t.x0)) * kSubpixels + kSubpixels / 2;
        const int64_t sx1 = int64_t(std::min(tx * kTileSize + kTileSize - 1, t.x1)) * kSubpixels + kSubpixels / 2;
        const int64_t sy0 = int64_t(std::max(ty * kTileSize, t.y0)) * kSubpixels + kSubpixels / 2;
        const int64_t sy1 = int64_t(std::min(ty * kTileSize + kTileSize - 1, t.y1)) * kSubpixels + kSubpixels / 2;
        bool outside = false;
        for (int k = 0; k < 3 && !outside; ++k) {
          const int64_t ex = t.A[k] > 0 ? sx1 : sx0;
          const int64_t ey = t.B[k] > 0 ? sy1 : sy0;
          outside = t.A[k] * ex + t.B[k] * ey + t.C[k] < 0;
        }
        if (outside) continue;
      }
      chunk.bins[static_cast<size_t>(ty) * sp.tiles_x + tx].push_back(index);
    }
  }
}

}  // namespace

SetupParams make_setup_params(const DrawState& s, int fb_width, int fb_height, int stride,
                              const Interp* interp) {
  SetupParams sp;
  sp.vp_x = s.viewport.x;
  sp.vp_y = s.viewport.y;
  sp.vp_w = s.viewport.width;
  sp.vp_h = s.viewport.height;
  // glDepthRange values are clamped to [0, 1] (GL 4.5 §13.6.1).
  sp.depth_near = std::clamp(s.depth_near, 0.0f, 1.0f);
  sp.depth_far = std::clamp(s.depth_far, 0.0f, 1.0f);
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
  sp.stride = stride;
  sp.interp = interp;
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

void reset_chunk(Chunk& chunk, int tiles) {
  chunk.tris.clear();
  chunk.clipped.clear();
  if (static_cast<int>(chunk.bins.size()) < tiles) chunk.bins.resize(tiles);
  for (int i = 0; i < tiles; ++i) chunk.bins[i].clear();
}

void project_vertices(const float* pt, size_t begin, size_t end, const SetupParams& sp,
                      WinVertex* win) {
  for (size_t i = begin; i < end; ++i) {
    const float* v = pt + i * sp.stride;
    // Non-finite, or w = 0 at the eye point (inside every plane yet not projectable).
    if (!finite4(v) || !(v[3] > 0.0f || outcode(v, sp) != 0)) {
      win[i] = WinVertex{0, 0, 0.0f, 0.0f, kNonFinite};
      continue;
    }
    const unsigned code = outcode(v, sp);
    win[i] = code ? WinVertex{0, 0, 0.0f, 0.0f, code} : project(v, sp);
  }
}

void setup_triangle(const float* pt, const WinVertex* win, uint32_t r0, uint32_t r1,
                    uint32_t r2, uint32_t prim_id, const SetupParams& sp, Chunk& chunk) {
  const uint32_t c0 = win[r0].outcode, c1 = win[r1].outcode, c2 = win[r2].outcode;
  // Non-finite positions have no defined window position: the primitive is dropped.
  if ((c0 | c1 | c2) & kNonFinite) return;
  if (c0 & c1 & c2) return;  // entirely outside one plane
  if ((c0 | c1 | c2) == 0) {
    setup_window_triangle({win[r0], r0}, {win[r1], r1}, {win[r2], r2}, r2, prim_id, sp, chunk);
    return;
  }
  const int stride = sp.stride;
  const float* p0 = pt + size_t(r0) * stride;
  const float* p1 = pt + size_t(r1) * stride;
  const float* p2 = pt + size_t(r2) * stride;

  // Sutherland-Hodgman against the planes some vertex is outside of, in a fixed order.
  const size_t need = size_t(kMaxPolygon) * kPlanes * stride;
  if (chunk.scratch.size() < need) chunk.scratch.resize(need);
  float* fresh = chunk.scratch.data();  // storage for vertices made by clipping
  int fresh_count = 0;
  PolyVertex buf[2][kMaxPolygon];
  int n = 3;
  buf[0][0] = {p0, r0};
  buf[0][1] = {p1, r1};
  buf[0][2] = {p2, r2};
  int cur = 0;
  const unsigned planes = c0 | c1 | c2;
  for (int p = 0; p < kPlanes && n >= 3; ++p) {
    if (!(planes & (1u << p))) continue;
    PolyVertex* in = buf[cur];
    PolyVertex* out = buf[cur ^ 1];
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const PolyVertex& a = in[i];
      const PolyVertex& b = in[(i + 1) % n];
      const double da = plane_distance(p, a.data, sp);
      const double db = plane_distance(p, b.data, sp);
      if (da >= 0.0) out[m++] = a;
      if ((da >= 0.0) != (db >= 0.0)) {
        float* dst = fresh + size_t(fresh_count++) * stride;
        if (da >= 0.0) intersect(a.data, b.data, da, db, sp, dst);
        else intersect(b.data, a.data, db, da, sp, dst);
        out[m++] = {dst, kClippedVertex};
      }
    }
    n = m;
    cur ^= 1;
  }
  if (n < 3) return;

  SetupVertex w[kMaxPolygon];
  for (int i = 0; i < n; ++i) {
    const PolyVertex& pv = buf[cur][i];
    if (!(pv.data[3] > 0.0f)) return;  // only the eye point itself can get here
    uint32_t ref = pv.ref;
    if (ref == kClippedVertex) {
      // Keep the new vertex for the tile workers, which interpolate its varyings.
      ref = kClippedVertex | static_cast<uint32_t>(chunk.clipped.size() / stride);
      chunk.clipped.insert(chunk.clipped.end(), pv.data, pv.data + stride);
    }
    // Corners that survived clipping project exactly as in project_vertices.
    w[i] = {project(pv.data, sp), ref};
  }
  // The clipped polygon is convex: a fan from its first vertex. Every piece keeps the
  // primitive's id and provoking vertex.
  for (int i = 1; i + 1 < n; ++i) setup_window_triangle(w[0], w[i], w[i + 1], r2, prim_id, sp, chunk);
}

}  // namespace xh
