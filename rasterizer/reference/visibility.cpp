// Reference visibility with Embree, the rasterizer's id and depth buffers, and their
// comparison (see visibility.h).
#include "rasterizer/reference/visibility.h"

#include <embree3/rtcore.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include "rasterizer/error.h"

namespace xh {
namespace {

struct FilterData {
  const glm::vec4* clip;
  const uint32_t* indices;
  bool cull_back;
};

// Embree's barycentrics (u, v) weight vertices 1 and 2 of the hit triangle.
glm::dvec2 clip_zw(const FilterData& d, unsigned prim, float u, float v) {
  const glm::dvec4 a(d.clip[d.indices[3 * prim]]), b(d.clip[d.indices[3 * prim + 1]]), c(d.clip[d.indices[3 * prim + 2]]);
  const double w0 = 1.0 - double(u) - double(v);
  return glm::dvec2(w0 * a.z + double(u) * b.z + double(v) * c.z, w0 * a.w + double(u) * b.w + double(v) * c.w);
}

// Back facing: clockwise in window space. For vertices in front of the eye the sign of
// det[(x, y, w) of the three vertices] is the sign of the window-space area.
bool back_facing(const FilterData& d, unsigned prim) {
  const glm::dvec4 pa(d.clip[d.indices[3 * prim]]), pb(d.clip[d.indices[3 * prim + 1]]), pc(d.clip[d.indices[3 * prim + 2]]);
  const glm::dvec3 a(pa.x, pa.y, pa.w), b(pb.x, pb.y, pb.w), c(pc.x, pc.y, pc.w);
  return glm::determinant(glm::dmat3(a, b, c)) < 0.0;
}

// Rejects hits the rasterizer would not draw: clipped by the near or far plane, culled.
void filter(const RTCFilterFunctionNArguments* args) {
  const auto* d = static_cast<const FilterData*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
    const glm::dvec2 zw = clip_zw(*d, prim, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i));
    if (zw.x < -zw.y || zw.x > zw.y || (d->cull_back && back_facing(*d, prim))) args->valid[i] = 0;
  }
}

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};

// The program the rasterizer draws the id buffer with: gl_Position as given, the
// primitive's id + 1 into an R32UI target.
struct IdProgram {
  template <class T> struct Attribs {
    tvec4<T> position;
  };
  template <class T> struct Varyings {};
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
  }
  template <class T>
  XH_INLINE void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 1>& out) const {
    out.ucolor[0] = int_t<T>(gl.gl_PrimitiveID + 1);
  }
};

// Window-space geometry of one triangle, in double, for the classification: its vertices
// as homogeneous 2D points scaled to pixels (x w/2, y h/2, w).
struct WindowTriangle {
  glm::dvec3 p[3];
  double z[3], w[3];
};

WindowTriangle window_triangle(const VisibilityScene& s, uint32_t prim, int width, int height) {
  WindowTriangle t;
  for (int k = 0; k < 3; ++k) {
    const glm::vec4 c = s.clip[s.indices[3 * size_t(prim) + size_t(k)]];
    t.p[k] = glm::dvec3(double(c.x) * width / 2.0, double(c.y) * height / 2.0, double(c.w));
    t.z[k] = double(c.z);
    t.w[k] = double(c.w);
  }
  return t;
}

// The point of pixel (x, y) in the same homogeneous form.
glm::dvec3 pixel_point(int x, int y, int width, int height) {
  return glm::dvec3(x + 0.5 - width / 2.0, y + 0.5 - height / 2.0, 1.0);
}

// Signed distances (pixels) of the pixel centre to the three edge lines, positive inside
// for a front-facing (counter-clockwise) triangle; and the window depth of the triangle's
// plane along the pixel's ray.
struct PixelInTriangle {
  double edge[3];
  double depth;
};

PixelInTriangle locate(const WindowTriangle& t, const glm::dvec3& P) {
  PixelInTriangle r;
  double lam[3], sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3& a = t.p[(k + 1) % 3];
    const glm::dvec3& b = t.p[(k + 2) % 3];
    const glm::dvec3 L = glm::cross(a, b);  // the line through the projections of a and b
    const double n = std::hypot(L.x, L.y);
    r.edge[k] = n > 0.0 ? glm::dot(L, P) / n : 0.0;
    lam[k] = glm::dot(L, P);  // Cramer: the weight of vertex k of the point on the ray
    sum += lam[k];
  }
  double z = 0.0, w = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double l = sum != 0.0 ? lam[k] / sum : 1.0 / 3.0;
    z += l * t.z[k];
    w += l * t.w[k];
  }
  r.depth = w != 0.0 ? 0.5 * z / w + 0.5 : 0.5;
  // Orientation: the edge functions of a clockwise triangle are negative inside.
  const double area = glm::determinant(glm::dmat3(t.p[0], t.p[1], t.p[2]));
  if (area < 0.0)
    for (double& e : r.edge) e = -e;
  return r;
}

}  // namespace

struct ReferenceScene::Impl {
  std::unique_ptr<RTCDeviceTy, DeviceDeleter> device;
  std::unique_ptr<RTCSceneTy, SceneDeleter> scene;
  FilterData fd{};
  std::unique_ptr<tbb::global_control> limit;
};

ReferenceScene::ReferenceScene(const VisibilityScene& s, int threads) : impl_(new Impl) {
  std::unique_ptr<Impl> guard(impl_);
  if (s.indices.size() % 3 != 0) throw Error("reference: the index count is not a multiple of 3");
  for (uint32_t i : s.indices) {
    if (i >= s.clip.size()) throw Error("reference: index " + std::to_string(i) + " is out of range");
  }
  const std::string config = "threads=" + std::to_string(threads > 0 ? threads : 0);
  impl_->device.reset(rtcNewDevice(config.c_str()));
  if (!impl_->device) throw Error("reference: cannot create the Embree device");
  if (threads > 0) impl_->limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  impl_->scene.reset(rtcNewScene(impl_->device.get()));
  RTCScene scene = impl_->scene.get();
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  const size_t nt = s.indices.size() / 3;
  impl_->fd = FilterData{s.clip.data(), s.indices.data(), s.cull_back};
  if (nt > 0) {
    RTCGeometry g = rtcNewGeometry(impl_->device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), s.clip.size()));
    for (size_t v = 0; v < s.clip.size(); ++v) {
      const glm::vec4 c = s.clip[v];
      const bool finite = std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.w);
      vb[3 * v] = finite ? c.x : 0.0f;
      vb[3 * v + 1] = finite ? c.y : 0.0f;
      vb[3 * v + 2] = finite ? c.w : 0.0f;
    }
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    std::copy(s.indices.begin(), s.indices.end(), ib);
    rtcSetGeometryUserData(g, &impl_->fd);
    rtcSetGeometryIntersectFilterFunction(g, filter);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(scene);
  guard.release();
}

ReferenceScene::~ReferenceScene() { delete impl_; }

ReferenceScene::Hit ReferenceScene::cast(double u, double v) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
  rh.ray.dir_x = float(u);
  rh.ray.dir_y = float(v);
  rh.ray.dir_z = 1.0f;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = ~0u;
  rh.ray.time = 0.0f;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene.get(), &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  const glm::dvec2 zw = clip_zw(impl_->fd, rh.hit.primID, rh.hit.u, rh.hit.v);
  h.prim = rh.hit.primID + 1;
  h.w = zw.y;
  h.depth = 0.5 * zw.x / zw.y + 0.5;
  return h;
}

VisibilityBuffers ReferenceScene::visibility(int w, int h) const {
  VisibilityBuffers out;
  visibility(w, h, out);
  return out;
}

void ReferenceScene::visibility(int w, int h, VisibilityBuffers& out) const {
  if (w < 1 || h < 1 || w > kMaxTextureSize || h > kMaxTextureSize) throw Error("reference: bad size");
  RTCScene scene = impl_->scene.get();
  const FilterData& fd = impl_->fd;
  out.width = w;
  out.height = h;
  out.prim.assign(size_t(w) * size_t(h), 0);
  out.depth.assign(size_t(w) * size_t(h), 1.0f);
  tbb::parallel_for(0, h, [&](int y) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring pixels: coherent packets
    for (int x = 0; x < w; x += 16) {
      // A packet of 16 rays along the row (Embree's SIMD-width packets).
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      for (int i = 0; i < 16; ++i) {
        const int px = std::min(x + i, w - 1);
        valid[i] = x + i < w ? -1 : 0;
        rh.ray.org_x[i] = rh.ray.org_y[i] = rh.ray.org_z[i] = 0.0f;
        rh.ray.dir_x[i] = float((px + 0.5) / w * 2.0 - 1.0);
        rh.ray.dir_y[i] = float((y + 0.5) / h * 2.0 - 1.0);
        rh.ray.dir_z[i] = 1.0f;
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
        rh.ray.mask[i] = ~0u;
        rh.ray.time[i] = 0.0f;
        rh.ray.flags[i] = 0;
        rh.ray.id[i] = unsigned(i);
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, &ctx, &rh);
      for (int i = 0; i < 16 && x + i < w; ++i) {
        if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
        const size_t k = size_t(y) * size_t(w) + size_t(x + i);
        out.prim[k] = rh.hit.primID[i] + 1;
        const glm::dvec2 zw = clip_zw(fd, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i]);
        out.depth[k] = float(0.5 * zw.x / zw.y + 0.5);
      }
    }
  });
}

VisibilityBuffers reference_visibility(const VisibilityScene& s, int w, int h, int threads) {
  return ReferenceScene(s, threads).visibility(w, h);
}

VisibilityBuffers raster_visibility(Renderer& r, const VisibilityScene& s, int w, int h) {
  VisibilityBuffers out;
  VisibilityTargets t;
  raster_visibility(r, s, w, h, out, t);
  return out;
}

void raster_visibility(Renderer& r, const VisibilityScene& s, int w, int h, VisibilityBuffers& out, VisibilityTargets& targets) {
  // The clip positions are the vertex attribute: a span over them, no copy.
  static_assert(sizeof(IdProgram::Attribs<float>) == sizeof(glm::vec4));
  const std::span<const IdProgram::Attribs<float>> verts(reinterpret_cast<const IdProgram::Attribs<float>*>(s.clip.data()),
                                                          s.clip.size());
  if (targets.ids.width() != w || targets.ids.height() != h) {
    targets.ids = Texture(Format::r32ui, w, h);
    targets.depth = Texture(Format::depth32f, w, h);
  }
  Texture& ids = targets.ids;
  Texture& depth = targets.depth;
  r.clear_uint(ids, 0);
  r.clear_depth(depth, 1.0f);
  Framebuffer fb;
  fb.color[0] = &ids;
  fb.depth = &depth;
  DrawState st;
  st.viewport = {0, 0, w, h};
  st.depth_test = true;
  st.cull = s.cull_back ? CullFace::back : CullFace::none;
  IdProgram p;
  r.draw_elements(st, fb, p, verts, Topology::triangles, IndexBuffer{IndexType::u32, s.indices.data(), s.indices.size()});
  out.width = w;
  out.height = h;
  out.prim.resize(size_t(w) * size_t(h));
  out.depth.resize(size_t(w) * size_t(h));
  for (int y = 0; y < h; ++y) {
    std::memcpy(&out.prim[size_t(y) * size_t(w)], ids.texels<uint32_t>() + size_t(y) * size_t(ids.pitch()), size_t(w) * 4);
    std::memcpy(&out.depth[size_t(y) * size_t(w)], depth.texels<float>() + size_t(y) * size_t(depth.pitch()), size_t(w) * 4);
  }
}

VisibilityReport compare_visibility(const VisibilityScene& s, const VisibilityBuffers& raster, const VisibilityBuffers& ref,
                                    double edge_tolerance, double depth_tolerance) {
  if (raster.width != ref.width || raster.height != ref.height) throw Error("compare_visibility: the buffers differ in size");
  const int w = ref.width, h = ref.height;
  VisibilityReport rep;
  rep.edge_tolerance = edge_tolerance;
  rep.depth_tolerance = depth_tolerance;
  rep.pixels = uint64_t(w) * uint64_t(h);
  rep.image = Texture(Format::rgba8, w, h);
  uint32_t* img = rep.image.texels<uint32_t>();
  auto on_edge = [&](uint32_t prim, const glm::dvec3& P) {
    const PixelInTriangle l = locate(window_triangle(s, prim - 1, w, h), P);
    const double inside = std::min({l.edge[0], l.edge[1], l.edge[2]});
    bool near_edge = false;
    for (double e : l.edge) near_edge = near_edge || std::abs(e) <= edge_tolerance;
    // The near and far planes cut triangles along lines that are not their edges.
    const bool near_clip = std::abs(l.depth) <= 1e-5 || std::abs(l.depth - 1.0) <= 1e-5;
    return inside >= -edge_tolerance && (near_edge || near_clip);
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t k = size_t(y) * size_t(w) + size_t(x);
      const uint32_t a = raster.prim[k], b = ref.prim[k];
      uint32_t colour;
      if (a || b) ++rep.covered;
      if (a == b) {
        ++rep.agree;
        const uint32_t g = a ? uint32_t(std::lround(std::clamp(1.0 - double(ref.depth[k]), 0.0, 1.0) * 200.0)) + 40 : 255;
        colour = 0xFF000000u | g | g << 8 | g << 16;
        if (a) {
          // The rasterizer draws the triangle with its vertices snapped to 1/256 pixel
          // (GL's sub-pixel precision): its depth at the pixel centre may move by the
          // depth slope times that much, on top of float rounding.
          const double d = std::abs(double(raster.depth[k]) - double(ref.depth[k]));
          rep.max_depth_difference = std::max(rep.max_depth_difference, d);
          if (d > depth_tolerance) {
            const WindowTriangle t = window_triangle(s, a - 1, w, h);
            const glm::dvec3 P = pixel_point(x, y, w, h);
            const double d0 = locate(t, P).depth;
            const double slope = std::abs(locate(t, P + glm::dvec3(1.0, 0.0, 0.0)).depth - d0) +
                                 std::abs(locate(t, P + glm::dvec3(0.0, 1.0, 0.0)).depth - d0);
            if (d > depth_tolerance + slope * (2.0 / 256.0)) ++rep.depth_errors;
          }
        }
      } else {
        const glm::dvec3 P = pixel_point(x, y, w, h);
        if ((a && on_edge(a, P)) || (b && on_edge(b, P))) {
          ++rep.edge_ties;
          colour = 0xFF00E0FFu;  // yellow
        } else if (a && b &&
                   std::abs(locate(window_triangle(s, a - 1, w, h), P).depth - locate(window_triangle(s, b - 1, w, h), P).depth) <=
                       depth_tolerance) {
          ++rep.depth_ties;
          colour = 0xFFFF8000u;  // blue
        } else {
          ++rep.errors;
          colour = 0xFF0000FFu;  // red
        }
      }
      img[size_t(y) * size_t(rep.image.pitch()) + size_t(x)] = colour;
    }
  return rep;
}

std::string VisibilityReport::summary() const {
  char b[512];
  std::snprintf(b, sizeof(b),
                "%llu pixels, %llu covered: %llu agree, %llu edge ties (%.3f%% of covered), %llu depth ties, %llu errors; "
                "depth on agreeing pixels: max difference %.3g, %llu over %.3g",
                (unsigned long long)pixels, (unsigned long long)covered, (unsigned long long)agree,
                (unsigned long long)edge_ties, covered ? 100.0 * double(edge_ties) / double(covered) : 0.0,
                (unsigned long long)depth_ties, (unsigned long long)errors, max_depth_difference,
                (unsigned long long)depth_errors, depth_tolerance);
  return b;
}

}  // namespace xh
