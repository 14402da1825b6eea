// Adjacency building (see adjacency.h).
#include "rasterizer/adjacency.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>

#include "rasterizer/error.h"

namespace xh {

namespace {

uint32_t bits(float f) {
  if (f == 0.0f) f = 0.0f;  // -0 and +0 are one point
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

struct Key3 {
  int64_t x, y, z;
  bool operator==(const Key3&) const = default;
};
struct Key3Hash {
  size_t operator()(const Key3& k) const {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(k.y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.z) + 0x94D049BB133111EBull + (h << 6) + (h >> 2);
    return static_cast<size_t>(h);
  }
};

// weld[v] = the first vertex (in index order) at v's position: deterministic.
void weld_into(std::span<const glm::vec3> p, float eps, std::vector<uint32_t>& weld) {
  const size_t n = p.size();
  weld.resize(n);
  if (eps > 0.0f) {
    // Grid of cells of side eps: a vertex within eps of another lies in one of the 27
    // cells around its own. The earliest such vertex is its representative.
    std::unordered_map<Key3, std::vector<uint32_t>, Key3Hash> grid;
    grid.reserve(n);
    const double inv = 1.0 / double(eps);
    // Cells far beyond any real model's extent collapse into the last one (no overflow).
    auto cell = [&](float x) {
      return static_cast<int64_t>(std::clamp(std::floor(double(x) * inv), -4.0e18, 4.0e18));
    };
    for (size_t v = 0; v < n; ++v) {
      const glm::vec3 q = p[v];
      if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
        weld[v] = static_cast<uint32_t>(v);
        continue;
      }
      const Key3 c{cell(q.x), cell(q.y), cell(q.z)};
      uint32_t best = static_cast<uint32_t>(v);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            auto it = grid.find(Key3{c.x + dx, c.y + dy, c.z + dz});
            if (it == grid.end()) continue;
            for (uint32_t r : it->second) {
              const glm::vec3 d = p[r] - q;
              if (r < best && std::abs(d.x) <= eps && std::abs(d.y) <= eps && std::abs(d.z) <= eps) best = r;
            }
          }
      weld[v] = best;
      if (best == v) grid[c].push_back(best);  // only representatives are searched
    }
    return;
  }
  std::unordered_map<Key3, uint32_t, Key3Hash> seen;
  seen.reserve(n);
  for (size_t v = 0; v < n; ++v) {
    const glm::vec3 q = p[v];
    if (std::isnan(q.x) || std::isnan(q.y) || std::isnan(q.z)) {
      weld[v] = static_cast<uint32_t>(v);
      continue;
    }
    auto [it, fresh] = seen.try_emplace(Key3{bits(q.x), bits(q.y), bits(q.z)}, static_cast<uint32_t>(v));
    weld[v] = fresh ? static_cast<uint32_t>(v) : it->second;
  }
}

}  // namespace

std::vector<uint32_t> weld_positions(std::span<const glm::vec3> positions, float weld_epsilon) {
  if (!(weld_epsilon >= 0.0f) || !std::isfinite(weld_epsilon)) throw Error("weld: epsilon must be finite and >= 0");
  std::vector<uint32_t> weld;
  weld_into(positions, weld_epsilon, weld);
  return weld;
}

AdjacencyReport build_adjacency(std::span<const uint32_t> indices, std::span<const glm::vec3> positions,
                                std::vector<uint32_t>& adjacency, const AdjacencyOptions& options,
                                std::vector<AdjacencyEdge>* audit) {
  if (indices.size() % 3 != 0) {
    throw Error("adjacency: " + std::to_string(indices.size()) + " indices is not a whole number of triangles");
  }
  if (!(options.weld_epsilon >= 0.0f) || !std::isfinite(options.weld_epsilon)) {
    throw Error("adjacency: weld epsilon must be finite and >= 0");
  }
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= positions.size()) {
      throw Error("adjacency: index " + std::to_string(indices[i]) + " at position " + std::to_string(i) +
                  " is out of range for " + std::to_string(positions.size()) + " vertices");
    }
  }
  AdjacencyReport rep;
  const size_t tris = indices.size() / 3;
  rep.triangles = tris;
  rep.vertices = positions.size();
  std::vector<uint32_t> weld;
  weld_into(positions, options.weld_epsilon, weld);
  for (size_t v = 0; v < weld.size(); ++v) {
    if (weld[v] == v) ++rep.unique_positions;
    else ++rep.welded_vertices;
  }

  // Every half-edge of a non-degenerate triangle, keyed by its welded end points
  // (unordered); sorting by (key, half-edge) makes the groups and their order fixed.
  struct HalfEdge {
    uint64_t key;
    uint32_t he;  // 3 t + k: edge from corner k to corner k+1
  };
  std::vector<HalfEdge> edges;
  edges.reserve(indices.size());
  if (audit) audit->clear();
  auto edge_of = [&](uint32_t he, EdgeKind kind) {
    return AdjacencyEdge{indices[he], indices[3 * (he / 3) + (he % 3 + 1) % 3], kind};
  };
  adjacency.resize(indices.size() * 2);
  for (size_t t = 0; t < tris; ++t) {
    const uint32_t w[3] = {weld[indices[3 * t]], weld[indices[3 * t + 1]], weld[indices[3 * t + 2]]};
    for (int k = 0; k < 3; ++k) {
      adjacency[6 * t + 2 * k] = indices[3 * t + k];
      // Default: the border rule (the triangle's own opposite corner).
      adjacency[6 * t + 2 * k + 1] = indices[3 * t + (k + 2) % 3];
    }
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) {
      ++rep.degenerate_triangles;
      if (audit) {
        for (int k = 0; k < 3; ++k) audit->push_back(edge_of(static_cast<uint32_t>(3 * t + k), EdgeKind::degenerate));
      }
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = w[k], b = w[(k + 1) % 3];
      edges.push_back({static_cast<uint64_t>(std::min(a, b)) << 32 | std::max(a, b), static_cast<uint32_t>(3 * t + k)});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const HalfEdge& x, const HalfEdge& y) { return x.key != y.key ? x.key < y.key : x.he < y.he; });
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    const size_t n = j - i;
    EdgeKind kind = EdgeKind::nonmanifold;
    if (n == 1) {
      ++rep.border_edges;
      kind = EdgeKind::border;
    } else if (n == 2) {
      ++rep.interior_edges;
      // The same edge by index, in either direction, or only by position (welded).
      const AdjacencyEdge e0 = edge_of(edges[i].he, kind), e1 = edge_of(edges[i + 1].he, kind);
      const bool same = (e0.a == e1.a && e0.b == e1.b) || (e0.a == e1.b && e0.b == e1.a);
      kind = same ? EdgeKind::interior : EdgeKind::seam;
      if (!same) ++rep.seam_edges;
      for (int s = 0; s < 2; ++s) {
        const uint32_t he = edges[i + s].he, other = edges[i + 1 - s].he;
        const uint32_t ot = other / 3, ok = other % 3;
        adjacency[6 * (he / 3) + 2 * (he % 3) + 1] = indices[3 * ot + (ok + 2) % 3];
      }
    } else {
      ++rep.nonmanifold_edges;
    }
    if (audit) audit->push_back(edge_of(edges[i].he, kind));
    i = j;
  }
  return rep;
}

}  // namespace xh
