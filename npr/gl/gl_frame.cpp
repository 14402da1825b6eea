// The GL path (gl_frame.h): the passes of render_frame (npr/frame.cpp), in the same order
// with the same state, issued to OpenGL 4.5 (direct state access) with the GLSL twins.
#include "npr/gl/gl_frame.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <map>

#include "npr/gl/glsl_sources.h"
#include "rasterizer/error.h"

namespace xh {

const char* glsl_source(const std::string& name) {
  for (const GlslSource& s : glsl_sources()) {
    if (name == s.name) return s.text;
  }
  throw Error("GL: no GLSL file '" + name + "'");
}

const std::vector<GlHostParam>& gl_host_params() {
  static const std::vector<GlHostParam> table = {
      {"diffuse.diffuse", "the colour attribute (surface_vertices writes it into every vertex where the model has no colours)"},
      {"toon.diffuse", "the colour attribute (as diffuse.diffuse)"},
      {"rim.diffuse", "the colour attribute (as diffuse.diffuse)"},
      {"gooch.diffuse", "the colour attribute (as diffuse.diffuse)"},
      {"outlines.line_width", "glLineWidth"},
      {"outlines.reference_height", "glLineWidth (the width scaled to the image)"},
      {"pixelation.anchored", "the passes' sizes and the snapped projection"},
  };
  return table;
}

namespace {

bool is_host(const std::string& filter, const std::string& name) {
  const std::string q = filter + "." + name;
  for (const GlHostParam& h : gl_host_params()) {
    if (q == h.name) return true;
  }
  return false;
}

const char* glsl_type(ParamType t) {
  switch (t) {
    case ParamType::f32: return "float";
    case ParamType::i32: return "int";
    case ParamType::flag: return "bool";
    case ParamType::color: return "vec3";
    case ParamType::choice: return "int";
  }
  return "float";
}

}  // namespace

std::string glsl_param_uniforms(const std::string& filter, const std::vector<ParamRef>& params) {
  std::string out = "// " + filter + "'s parameters (params.h), declared by the GL path\n";
  for (const ParamRef& p : params) {
    if (is_host(filter, p.name)) continue;
    out += std::string("uniform ") + glsl_type(p.type) + " " + p.name + ";\n";
  }
  return out;
}

namespace {

constexpr const char* kVersion = "#version 450 core\n";

// Every parameter list by filter name, from a chain's instances.
std::vector<ParamRef> filter_params(FilterChain& chain, const std::string& filter) {
  std::vector<ParamRef> out;
  for (const FilterChain::NamedParam& p : chain.params()) {
    if (p.filter == filter) out.push_back(p.ref);
  }
  return out;
}

void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  char b[96];
  std::snprintf(b, sizeof(b), "GL: %s: error 0x%04x", where, unsigned(e));
  while (glGetError() != GL_NO_ERROR) {
  }
  throw Error(b);
}

GLuint compile(GLenum stage, const std::vector<std::string>& parts, const std::string& what) {
  std::vector<const char*> texts;
  for (const std::string& p : parts) texts.push_back(p.c_str());
  const GLuint s = glCreateShader(stage);
  glShaderSource(s, GLsizei(texts.size()), texts.data(), nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    glDeleteShader(s);
    std::string first = log;
    first = first.substr(0, first.find('\n'));
    throw Error("GL: compiling " + what + ": " + first);
  }
  return s;
}

// A sampler's state as GL texture parameters (the CPU's SamplerState, sampler.h).
void apply_sampler(GLuint tex, const SamplerState& s, bool mipmapped) {
  auto wrap = [](Wrap w) {
    return w == Wrap::repeat ? GL_REPEAT : w == Wrap::clamp_to_edge ? GL_CLAMP_TO_EDGE : GL_MIRRORED_REPEAT;
  };
  GLenum min = s.min_filter == Filter::nearest ? GL_NEAREST : GL_LINEAR;
  if (mipmapped && s.mip_filter != MipFilter::none) {
    const bool lin = s.mip_filter == MipFilter::linear;
    min = s.min_filter == Filter::nearest ? (lin ? GL_NEAREST_MIPMAP_LINEAR : GL_NEAREST_MIPMAP_NEAREST)
                                          : (lin ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR_MIPMAP_NEAREST);
  }
  glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GLint(min));
  glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, s.mag_filter == Filter::nearest ? GL_NEAREST : GL_LINEAR);
  glTextureParameteri(tex, GL_TEXTURE_WRAP_S, wrap(s.wrap_s));
  glTextureParameteri(tex, GL_TEXTURE_WRAP_T, wrap(s.wrap_t));
  glTextureParameterf(tex, GL_TEXTURE_LOD_BIAS, s.lod_bias);
  glTextureParameterf(tex, GL_TEXTURE_MIN_LOD, s.min_lod);
  glTextureParameterf(tex, GL_TEXTURE_MAX_LOD, s.max_lod);
}

struct GlFormat {
  GLenum internal, format, type;
};
GlFormat gl_format(Format f) {
  switch (f) {
    case Format::rgba8: return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE};
    case Format::srgb8_alpha8: return {GL_SRGB8_ALPHA8, GL_RGBA, GL_UNSIGNED_BYTE};
    case Format::rgba32f: return {GL_RGBA32F, GL_RGBA, GL_FLOAT};
    case Format::r32f: return {GL_R32F, GL_RED, GL_FLOAT};
    case Format::r32ui: return {GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT};
    case Format::depth32f: return {GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT};
  }
  return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE};
}

// A mip chain uploaded level by level (the CPU's levels, not glGenerateMipmap's).
GLuint upload(const MipTexture& m, const SamplerState& s) {
  GLuint tex = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &tex);
  const GlFormat f = gl_format(m.level(0).format());
  glTextureStorage2D(tex, m.levels(), f.internal, m.level(0).width(), m.level(0).height());
  for (int l = 0; l < m.levels(); ++l) {
    const Texture& t = m.level(l);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, t.pitch());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(tex, l, 0, 0, t.width(), t.height(), f.format, f.type, t.data());
  }
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTextureParameteri(tex, GL_TEXTURE_MAX_LEVEL, m.levels() - 1);
  apply_sampler(tex, s, m.levels() > 1);
  return tex;
}

}  // namespace

struct GlRenderer::Impl {
  GlContext context;
  GLuint vao = 0, post_vao = 0, vbo = 0, ebo = 0, adjacency_ebo = 0, fbo = 0;
  std::map<std::string, GLuint> programs;
  // What the uploaded vertex buffer was made of (surface_vertices' inputs), to fill and
  // upload it again only when one of them changed.
  struct VertexInputs {
    std::vector<glm::vec3> positions, normals, colors;
    std::vector<glm::vec2> uvs;
    bool model_colors = false;
    glm::vec3 color{0.0f};
    bool valid = false;
  } uploaded_from;
  std::vector<uint32_t> uploaded_indices;
  AdjacencyCache adjacency;
  // Base colour textures, held so their address is not reused while cached.
  std::map<const MipTexture*, std::pair<std::shared_ptr<const MipTexture>, GLuint>> textures;
  GLuint tam_light = 0, tam_dark = 0;
  // Render targets, kept between frames as a GL application keeps its FBOs.
  struct Target {
    GLuint id = 0;
    Format format = Format::rgba8;
    int w = 0, h = 0;
  };
  std::vector<Target> free_targets;
  int max_size = 0;

  explicit Impl(const GlContextOptions& o) : context(o) {
    glCreateVertexArrays(1, &vao);
    glCreateVertexArrays(1, &post_vao);
    glCreateBuffers(1, &vbo);
    glCreateBuffers(1, &ebo);
    glCreateBuffers(1, &adjacency_ebo);
    glCreateFramebuffers(1, &fbo);
    // The vertex buffer: SurfaceAttribs<float> (attribs.h), interleaved.
    using A = SurfaceAttribs<float>;
    static_assert(sizeof(A) == 11 * sizeof(float), "SurfaceAttribs<float> is not 11 packed floats");
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, sizeof(A));
    glVertexArrayElementBuffer(vao, ebo);
    const GLuint offsets[4] = {0, 3 * sizeof(float), 6 * sizeof(float), 8 * sizeof(float)};
    const GLint sizes[4] = {3, 3, 2, 3};
    for (GLuint a = 0; a < 4; ++a) {
      glEnableVertexArrayAttrib(vao, a);
      glVertexArrayAttribFormat(vao, a, sizes[a], GL_FLOAT, GL_FALSE, offsets[a]);
      glVertexArrayAttribBinding(vao, a, 0);
    }
    GLint size = 0, viewport[2] = {0, 0};
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &size);
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    max_size = std::min({size, viewport[0], viewport[1]});
    check_gl("setting up");
  }

  ~Impl() {
    for (auto& [k, p] : programs) glDeleteProgram(p);
    for (auto& [k, t] : textures) glDeleteTextures(1, &t.second);
    for (Target& t : free_targets) glDeleteTextures(1, &t.id);
    glDeleteTextures(1, &tam_light);
    glDeleteTextures(1, &tam_dark);
    glDeleteFramebuffers(1, &fbo);
    glDeleteBuffers(1, &vbo);
    glDeleteBuffers(1, &ebo);
    glDeleteBuffers(1, &adjacency_ebo);
    glDeleteVertexArrays(1, &vao);
    glDeleteVertexArrays(1, &post_vao);
  }

  Target take(Format f, int w, int h) {
    for (size_t i = free_targets.size(); i-- > 0;) {
      if (free_targets[i].format == f && free_targets[i].w == w && free_targets[i].h == h) {
        Target t = free_targets[i];
        free_targets.erase(free_targets.begin() + std::ptrdiff_t(i));
        return t;
      }
    }
    Target t{0, f, w, h};
    glCreateTextures(GL_TEXTURE_2D, 1, &t.id);
    glTextureStorage2D(t.id, 1, gl_format(f).internal, w, h);
    // Read by texelFetch only; NEAREST keeps the single level complete for any sampler.
    glTextureParameteri(t.id, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(t.id, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
  }
  void recycle(Target t) {
    if (!t.id) return;
    constexpr size_t kKept = 8;
    if (free_targets.size() == kKept) {
      glDeleteTextures(1, &free_targets.front().id);
      free_targets.erase(free_targets.begin());
    }
    free_targets.push_back(t);
  }

  // Binds the FBO with these attachments and sets the viewport.
  void bind_targets(const Target& color, const Target* depth) {
    glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT0, color.id, 0);
    glNamedFramebufferTexture(fbo, GL_DEPTH_ATTACHMENT, depth ? depth->id : 0, 0);
    glNamedFramebufferDrawBuffer(fbo, GL_COLOR_ATTACHMENT0);
    const GLenum status = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      char b[80];
      std::snprintf(b, sizeof(b), "GL: framebuffer incomplete (0x%04x)", unsigned(status));
      throw Error(b);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, color.w, color.h);
  }

  // A program from its stages' files; `uniforms` (the filter's parameters) and `defines`
  // go after #version in every stage.
  GLuint program(const std::string& key, const std::string& defines, const std::string& uniforms,
                 const std::vector<std::string>& vs, const std::vector<std::string>& gs, const std::vector<std::string>& fs) {
    auto it = programs.find(key);
    if (it != programs.end()) return it->second;
    const GLuint p = glCreateProgram();
    std::vector<GLuint> shaders;
    auto stage = [&](GLenum s, const std::vector<std::string>& files) {
      if (files.empty()) return;
      std::vector<std::string> parts = {kVersion, defines, uniforms};
      std::string names;
      for (const std::string& f : files) {
        parts.push_back("#line 1\n" + std::string(glsl_source(f)));
        names += (names.empty() ? "" : "+") + f;
      }
      const GLuint sh = compile(s, parts, key + " (" + names + ")");
      glAttachShader(p, sh);
      shaders.push_back(sh);
    };
    stage(GL_VERTEX_SHADER, vs);
    stage(GL_GEOMETRY_SHADER, gs);
    stage(GL_FRAGMENT_SHADER, fs);
    glBindAttribLocation(p, 0, "position");
    glBindAttribLocation(p, 1, "normal");
    glBindAttribLocation(p, 2, "texCoord0");
    glBindAttribLocation(p, 3, "color");
    glLinkProgram(p);
    for (GLuint s : shaders) glDeleteShader(s);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[2048] = {};
      glGetProgramInfoLog(p, sizeof(log), nullptr, log);
      glDeleteProgram(p);
      std::string first = log;
      throw Error("GL: linking " + key + ": " + first.substr(0, first.find('\n')));
    }
    // Texture units: the samplers each program names, in the order the passes bind them.
    const char* samplers[][2] = {{"baseColorTexture", "0"}, {"light_tones", "0"}, {"dark_tones", "1"},
                                 {"image", "0"},            {"gbuffer", "1"},     {"means", "0"}};
    for (auto& s : samplers) {
      const GLint loc = glGetUniformLocation(p, s[0]);
      if (loc >= 0) glProgramUniform1i(p, loc, s[1][0] - '0');
    }
    programs[key] = p;
    return p;
  }

  GLuint surface_program(FilterChain& chain, const std::string& filter, bool textured) {
    const std::string uniforms = glsl_param_uniforms(filter, filter_params(chain, filter));
    if (filter == "hatching") {
      return program("hatching", "#define UV_SCALE uv_scale\n", uniforms, {"surface.vert"}, {},
                     {"surface.glsl", "hatching.frag"});
    }
    std::vector<std::string> fs = {"surface.glsl"};
    if (filter == "toon" || filter == "rim") fs.push_back("rim_light.glsl");
    fs.push_back(filter + ".frag");
    fs.push_back("surface_main.frag");
    return program(filter + (textured ? "+texture" : ""), textured ? "#define UV_SCALE 1.0\n#define BASE_COLOR_TEXTURE\n" : "",
                   uniforms, {"surface.vert"}, {}, fs);
  }
  GLuint outline_program(FilterChain& chain) {
    return program("outlines", "", glsl_param_uniforms("outlines", filter_params(chain, "outlines")), {"outline.vert"},
                   {"outline.geom"}, {"outline.frag"});
  }
  GLuint gbuffer_program() { return program("gbuffer", "", "", {"surface.vert"}, {}, {"surface.glsl", "gbuffer.frag"}); }
  GLuint post_program(FilterChain& chain, const std::string& filter, const std::string& frag) {
    return program(frag, "", glsl_param_uniforms(filter, filter_params(chain, filter)), {"post.vert"}, {}, {frag});
  }
};

namespace {

void uniform(GLuint p, const char* name, const glm::mat4& m) {
  const GLint l = glGetUniformLocation(p, name);
  if (l >= 0) glProgramUniformMatrix4fv(p, l, 1, GL_FALSE, &m[0][0]);
}
void uniform(GLuint p, const char* name, const glm::mat3& m) {
  const GLint l = glGetUniformLocation(p, name);
  if (l >= 0) glProgramUniformMatrix3fv(p, l, 1, GL_FALSE, &m[0][0]);
}
void uniform(GLuint p, const char* name, const glm::vec4& v) {
  const GLint l = glGetUniformLocation(p, name);
  if (l >= 0) glProgramUniform4f(p, l, v.x, v.y, v.z, v.w);
}
void uniform(GLuint p, const char* name, float v) {
  const GLint l = glGetUniformLocation(p, name);
  if (l >= 0) glProgramUniform1f(p, l, v);
}
void uniform(GLuint p, const char* name, int v) {
  const GLint l = glGetUniformLocation(p, name);
  if (l >= 0) glProgramUniform1i(p, l, v);
}

// The camera's uniforms, as SeedSurface::set_transforms and Outline::set_transforms set them.
void set_transforms(GLuint p, const Transforms& tf, const glm::vec4& l_dir) {
  uniform(p, "PVM", tf.PVM);
  uniform(p, "VM", tf.VM);
  uniform(p, "m_view", tf.m_view);
  uniform(p, "m_normal", tf.m_normal);
  uniform(p, "l_dir", l_dir);
  uniform(p, "orthographic", tf.orthographic ? 1 : 0);
}

// A filter's parameters into its uniforms (the host ones are set by the pass).
void set_params(GLuint p, const std::string& filter, const std::vector<ParamRef>& params) {
  for (const ParamRef& r : params) {
    if (is_host(filter, r.name)) continue;
    const GLint l = glGetUniformLocation(p, r.name);
    if (l < 0) continue;  // not used by this variant (check_params reports it)
    switch (r.type) {
      case ParamType::f32: glProgramUniform1f(p, l, *static_cast<const float*>(r.value)); break;
      case ParamType::i32:
      case ParamType::choice: glProgramUniform1i(p, l, *static_cast<const int*>(r.value)); break;
      case ParamType::flag: glProgramUniform1i(p, l, *static_cast<const bool*>(r.value) ? 1 : 0); break;
      case ParamType::color: {
        const glm::vec3& c = *static_cast<const glm::vec3*>(r.value);
        glProgramUniform3f(p, l, c.x, c.y, c.z);
        break;
      }
    }
  }
}

}  // namespace

GlRenderer::GlRenderer(const GlContextOptions& options) : impl_(std::make_unique<Impl>(options)) {}
GlRenderer::~GlRenderer() = default;
const GlContext& GlRenderer::context() const { return impl_->context; }

Texture GlRenderer::render_frame(const FrameScene& scene, FilterChain& chain, int w, int h, FrameStats* stats,
                                 FrameCache* cache) {
  Impl& g = *impl_;
  g.context.make_current();
  if (w < 1 || h < 1 || w > g.max_size || h > g.max_size) {
    throw Error("GL: " + std::to_string(w) + "x" + std::to_string(h) + " is outside this driver's 1.." + std::to_string(g.max_size) +
                " pixels per side");
  }
  const FramePlan plan = plan_frame(scene, chain, w, h);
  const Mesh& mesh = *scene.mesh;
  FrameStats st;

  // The vertex and index buffers: filled and uploaded when what they are made of changes,
  // as a GL application uploads a static mesh once. Comparing the mesh's arrays with the
  // last upload's (bytes, so that a -0 is a change) costs less than filling the buffer
  // and comparing it every frame (22 MB written and 44 MB compared for the 1M-triangle
  // torus, on this thread, inside the GL frame's time).
  Impl::VertexInputs& up = g.uploaded_from;
  const auto same = [](const auto& a, const auto& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
  };
  const glm::vec3 surface_color = chain.surface_color();
  if (!up.valid || up.model_colors != chain.model_colors || std::memcmp(&up.color, &surface_color, sizeof(up.color)) != 0 ||
      !same(up.positions, mesh.positions) || !same(up.normals, mesh.normals) || !same(up.uvs, mesh.uvs) ||
      !same(up.colors, mesh.colors)) {
    std::vector<SurfaceAttribs<float>> verts;
    surface_vertices(mesh, chain.model_colors, surface_color, verts);
    glNamedBufferData(g.vbo, GLsizeiptr(verts.size() * sizeof(verts[0])), verts.data(), GL_STATIC_DRAW);
    up.positions = mesh.positions;
    up.normals = mesh.normals;
    up.uvs = mesh.uvs;
    up.colors = mesh.colors;
    up.model_colors = chain.model_colors;
    up.color = surface_color;
    up.valid = true;
  }
  if (mesh.indices != g.uploaded_indices) {
    glNamedBufferData(g.ebo, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)), mesh.indices.data(), GL_STATIC_DRAW);
    g.uploaded_indices = mesh.indices;
  }

  Impl::Target color = g.take(Format::rgba8, plan.sw, plan.sh), depth = g.take(Format::depth32f, plan.sw, plan.sh);
  g.bind_targets(color, &depth);
  const glm::vec4 bg(chain.background, 1.0f);
  glClearNamedFramebufferfv(g.fbo, GL_COLOR, 0, &bg.x);
  const float one = 1.0f;
  glClearNamedFramebufferfv(g.fbo, GL_DEPTH, 0, &one);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glFrontFace(GL_CCW);
  if (scene.cull_back) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
  if (chain.outlines) {
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(plan.offset.x, plan.offset.y);
  } else {
    glDisable(GL_POLYGON_OFFSET_FILL);
  }
  glBindVertexArray(g.vao);
  auto draw = [&](GLenum mode, size_t first, size_t count) {
    glDrawElements(mode, GLsizei(count), GL_UNSIGNED_INT, reinterpret_cast<const void*>(first * sizeof(uint32_t)));
    ++st.passes;
  };

  // ---- 1. surface ----
  const std::string& filter = chain.surface;
  const int coords = chain.hatching.coords;
  chain.hatching.coords = plan.hatching_coords;
  const std::vector<ParamRef> surface_params = filter_params(chain, filter);
  auto surface_program = [&](bool textured) {
    const GLuint p = g.surface_program(chain, filter, textured);
    set_transforms(p, plan.tf, chain.l_dir);
    set_params(p, filter, surface_params);
    glUseProgram(p);
    return p;
  };
  if (filter == "hatching") {
    const TonalArtMap& tam = shared_tonal_art_map();
    if (!g.tam_light) {
      Hatching hatch;
      hatch.use_map(tam);
      g.tam_light = upload(tam.light, hatch.light_tones.state);
      g.tam_dark = upload(tam.dark, hatch.dark_tones.state);
    }
    surface_program(false);
    glBindTextureUnit(0, g.tam_light);
    glBindTextureUnit(1, g.tam_dark);
    draw(GL_TRIANGLES, 0, mesh.indices.size());
  } else if (!mesh.parts.empty()) {
    for (const Mesh::Part& part : mesh.parts) {
      if (part_textured(mesh, part, plan)) {
        const Mesh::TextureRef& t = mesh.textures[size_t(part.texture)];
        auto it = g.textures.find(t.image.get());
        if (it == g.textures.end()) it = g.textures.emplace(t.image.get(), std::make_pair(t.image, upload(*t.image, t.sampler))).first;
        apply_sampler(it->second.second, t.sampler, t.image->levels() > 1);
        surface_program(true);
        glBindTextureUnit(0, it->second.second);
      } else {
        surface_program(false);
      }
      draw(GL_TRIANGLES, part.first, part.count);
    }
  } else {
    surface_program(false);
    draw(GL_TRIANGLES, 0, mesh.indices.size());
  }
  chain.hatching.coords = coords;
  check_gl("the surface pass");

  // ---- 2. outlines ----
  if (chain.outlines) {
    bool rebuilt = false;
    const std::vector<uint32_t>& adj = g.adjacency.get(mesh, &rebuilt);
    if (rebuilt) glNamedBufferData(g.adjacency_ebo, GLsizeiptr(adj.size() * sizeof(uint32_t)), adj.data(), GL_STATIC_DRAW);
    const GLuint p = g.outline_program(chain);
    set_transforms(p, plan.tf, chain.l_dir);
    set_params(p, "outlines", filter_params(chain, "outlines"));
    glUseProgram(p);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glLineWidth(plan.line_width);
    glVertexArrayElementBuffer(g.vao, g.adjacency_ebo);
    draw(GL_TRIANGLES_ADJACENCY, 0, adj.size());
    glVertexArrayElementBuffer(g.vao, g.ebo);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glLineWidth(1.0f);
    check_gl("the outline pass");
  }
  glDisable(GL_POLYGON_OFFSET_FILL);

  // ---- 3. G-buffer ----
  Impl::Target gbuf, gdepth;
  if (plan.needs_gbuffer) {
    gbuf = g.take(Format::rgba32f, plan.sw, plan.sh);
    gdepth = g.take(Format::depth32f, plan.sw, plan.sh);
    g.bind_targets(gbuf, &gdepth);
    glClearNamedFramebufferfv(g.fbo, GL_COLOR, 0, &plan.gbuffer_clear.x);
    glClearNamedFramebufferfv(g.fbo, GL_DEPTH, 0, &one);
    const GLuint p = g.gbuffer_program();
    set_transforms(p, plan.tf, chain.l_dir);
    uniform(p, "depth_scale", plan.depth_scale);
    glUseProgram(p);
    draw(GL_TRIANGLES, 0, mesh.indices.size());
    check_gl("the G-buffer pass");
  }

  // ---- 4. post passes ----
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glBindVertexArray(g.post_vao);
  auto post = [&](GLuint p, const Impl::Target& out) {
    g.bind_targets(out, nullptr);
    glUseProgram(p);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    ++st.passes;
  };
  Impl::Target current = color;
  for (const std::string& pass : chain.post) {
    const bool low = plan.anchored && current.w != w;
    if (pass == "sobel") {
      Impl::Target out = g.take(Format::rgba8, current.w, current.h);
      const GLuint p = g.post_program(chain, "sobel", "sobel.frag");
      set_params(p, "sobel", filter_params(chain, "sobel"));
      glBindTextureUnit(0, current.id);
      glBindTextureUnit(1, plan.needs_gbuffer ? gbuf.id : 0);
      post(p, out);
      g.recycle(current);
      current = out;
    } else {  // pixelation
      const int ps = plan.pixel_size;
      Impl::Target out = g.take(Format::rgba8, w, h), means;
      const std::vector<ParamRef> params = filter_params(chain, "pixelation");
      if (low) {
        glBindTextureUnit(0, current.id);  // anchored: the image already is the block means
      } else {
        means = g.take(Format::rgba8, (current.w + ps - 1) / ps, (current.h + ps - 1) / ps);
        const GLuint pm = g.post_program(chain, "pixelation", "pixelation_mean.frag");
        set_params(pm, "pixelation", params);
        glBindTextureUnit(0, current.id);
        post(pm, means);
        glBindTextureUnit(0, means.id);
      }
      const GLuint pu = g.post_program(chain, "pixelation", "pixelation_upscale.frag");
      set_params(pu, "pixelation", params);
      post(pu, out);
      g.recycle(means);
      g.recycle(current);
      current = out;
    }
    check_gl(pass == "sobel" ? "the Sobel pass" : "the pixelation passes");
  }
  glBindTextureUnit(0, 0);
  glBindTextureUnit(1, 0);

  // ---- read back ----
  if (current.w != w || current.h != h) throw Error("GL: internal: the frame ended at the wrong size");
  // Every texel of the w x h image is overwritten; the rows and columns past it (pitch
  // and storage padding) are never read as pixels.
  Texture image = cache ? cache->take(Format::rgba8, w, h) : Texture(Format::rgba8, w, h);
  glNamedFramebufferTexture(g.fbo, GL_COLOR_ATTACHMENT0, current.id, 0);
  glNamedFramebufferTexture(g.fbo, GL_DEPTH_ATTACHMENT, 0, 0);
  glNamedFramebufferReadBuffer(g.fbo, GL_COLOR_ATTACHMENT0);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.fbo);
  glPixelStorei(GL_PACK_ROW_LENGTH, image.pitch());
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, image.data());
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  check_gl("reading the image back");
  g.recycle(current);
  g.recycle(depth);
  g.recycle(gbuf);
  g.recycle(gdepth);
  if (stats) *stats = st;
  return image;
}

std::vector<GlParamCheck> GlRenderer::check_params(const FilterChain& c) {
  Impl& g = *impl_;
  g.context.make_current();
  FilterChain chain = c;
  // Each filter of the chain and the program the last frame drew it with (0: none yet).
  std::vector<std::pair<std::string, GLuint>> filters;
  auto find = [&](const std::string& key) {
    auto it = g.programs.find(key);
    return it == g.programs.end() ? 0u : it->second;
  };
  filters.push_back({chain.surface, find(chain.surface)});
  if (chain.outlines) filters.push_back({"outlines", find("outlines")});
  for (const std::string& p : chain.post) {
    if (p == "sobel") filters.push_back({"sobel", find("sobel.frag")});
    else filters.push_back({"pixelation", find("pixelation_upscale.frag")});
  }
  std::vector<GlParamCheck> out;
  for (const auto& [filter, p] : filters) {
    for (const ParamRef& r : filter_params(chain, filter)) {
      GlParamCheck k;
      k.filter = filter;
      k.name = r.name;
      k.host = is_host(filter, r.name);
      const GLint l = p ? glGetUniformLocation(p, r.name) : -1;
      if (l >= 0) {
        k.active = true;
        // The value GL holds, written back through a copy of the parameter.
        ParamRef copy = r;
        float f[3] = {0, 0, 0};
        GLint i = 0;
        bool b = false;
        glm::vec3 v(0.0f);
        switch (r.type) {
          case ParamType::f32: glGetUniformfv(p, l, f); copy.value = &f[0]; break;
          case ParamType::i32:
          case ParamType::choice: glGetUniformiv(p, l, &i); copy.value = &i; break;
          case ParamType::flag: glGetUniformiv(p, l, &i); b = i != 0; copy.value = &b; break;
          case ParamType::color: glGetUniformfv(p, l, f); v = glm::vec3(f[0], f[1], f[2]); copy.value = &v; break;
        }
        k.gl_value = param_value(copy);
      }
      out.push_back(k);
    }
  }
  check_gl("reading the uniforms back");
  return out;
}

}  // namespace xh
