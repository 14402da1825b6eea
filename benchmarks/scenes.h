// The benchmark scenes of issues 2 and 10: the torus, its camera and the Diffuse
// program, set up once so that every benchmark draws the same work.
#pragma once

#include <vector>

#include "io/torus.h"
#include "npr/camera.h"
#include "npr/diffuse.h"
#include "rasterizer/renderer.h"

namespace xh::bench {

struct TorusScene {
  Mesh mesh;
  std::vector<Diffuse::Attribs<float>> verts;
  Diffuse program;
  Texture color, depth;
  Framebuffer fb;
  DrawState state;
  IndexBuffer ib;

  TorusScene(int nu, int nv, int w, int h)
      : mesh(make_torus(nu, nv)), color(Format::rgba8, w, h), depth(Format::depth32f, w, h) {
    verts.resize(mesh.positions.size());
    for (size_t i = 0; i < verts.size(); ++i) {
      verts[i].position = tvec3<float>(mesh.positions[i]);
      verts[i].normal = tvec3<float>(mesh.normals[i]);
    }
    const glm::mat4 model = torus_benchmark_model();
    program.set_transforms(make_transforms(Camera{}, model, float(w) / float(h)));
    fb.color[0] = &color;
    fb.depth = &depth;
    state.viewport = {0, 0, w, h};
    state.depth_test = true;
    state.cull = CullFace::back;
    ib = {IndexType::u32, mesh.indices.data(), mesh.indices.size()};
  }

  // One frame: clear, draw. (The image stays in host memory: nothing to read back.)
  void frame(Renderer& r) {
    r.clear(color, glm::vec4(1.0f));
    r.clear_depth(depth, 1.0f);
    r.draw_elements(state, fb, program, std::span<const Diffuse::Attribs<float>>(verts),
                    Topology::triangles, ib);
  }
};

}  // namespace xh::bench
