// What every surface filter's fragment stage starts from (surface.h): the light direction,
// the direction to the eye, and the seed's Blinn-Phong highlight.
uniform mat4 m_view;
uniform vec4 l_dir;  // light direction, world space
uniform bool orthographic;

// l: towards the light, in eye space.
vec3 light() { return normalize(vec3(m_view * -l_dir)); }

// The seed's normalize(e) assumes a perspective camera; under an orthographic one every
// point sees the eye along +z.
vec3 eye_direction(vec3 e) { return orthographic ? vec3(0.0, 0.0, 1.0) : normalize(e); }

// if (i > 0.0) spec = specular * pow(max(dot(normalize(l + ee), nn), 0.0), shininess);
vec3 seed_specular(vec3 l, vec3 ee, vec3 nn, float i, vec3 specular, float shininess) {
  float intSpec = max(dot(normalize(l + ee), nn), 0.0);
  return i > 0.0 ? specular * pow(intSpec, shininess) : vec3(0.0);
}
