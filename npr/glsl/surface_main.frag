// The fragment stage's entry for the surface filters that shade a colour (diffuse, toon,
// rim, gooch): the filter's fragment(), with the base colour texture applied first where
// the material has one (material.h, BaseColorTextured).
in vec3 n, e, diffuse;
#ifdef BASE_COLOR_TEXTURE
uniform sampler2D baseColorTexture;
in vec2 uv;
#endif
out vec4 color;

void main() {
  vec3 d = diffuse;
#ifdef BASE_COLOR_TEXTURE
  d *= texture(baseColorTexture, uv).rgb;
#endif
  color = fragment(n, e, d);
}
