// The seed's vertex stage, shared by every surface filter (surface.h, SeedSurface::vertex).
// With UV_SCALE defined (hatching: uv_scale; the base colour texture: 1.0) it also passes
// the texture coordinate (hatching.h, material.h).
uniform mat4 PVM, VM;
uniform mat3 m_normal;

in vec3 position;
in vec3 normal;
in vec2 texCoord0;
in vec3 color;  // the model's colour, or the filter's diffuse as the attribute's current value

out vec3 n, e, diffuse;
#ifdef UV_SCALE
out vec2 uv;
#endif

void main() {
  vec4 p = vec4(position, 1.0);
  n = normalize(m_normal * normal);  // eye-space normal
  e = -vec3(VM * p);                 // towards the eye, in eye space
  diffuse = color;
#ifdef UV_SCALE
  uv = texCoord0 * UV_SCALE;
#endif
  gl_Position = PVM * p;
}
