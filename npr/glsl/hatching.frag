// Cross hatching (hatching.h): six hatch tones, packed three to a texture, blended by the
// light intensity with a tent weight per tone.
uniform sampler2D light_tones, dark_tones;  // tones 0-2 and 3-5 in R, G, B
in vec3 n, e, diffuse;
in vec2 uv;
out vec4 color;

void main() {
  vec3 l = light();
  vec3 nn = normalize(n);
  float i = min(max(dot(l, nn), 0.0) + ambient, 1.0);
  vec2 st = uv, dx = dFdx(uv), dy = dFdy(uv);
  if (coords == 1) {  // screen space
    float k = screen_scale / float(textureSize(light_tones, 0).x);
    st = gl_FragCoord.xy * k;
    dx = vec2(k, 0.0);
    dy = vec2(0.0, k);
  }
  vec4 t012 = textureGrad(light_tones, st, dx, dy);
  vec4 t345 = textureGrad(dark_tones, st, dx, dy);
  float x = i * 6.0;
#define tent(centre) max(1.0 - abs(x - (centre)), 0.0)
  float c = t012.x * tent(5.0) + t012.y * tent(4.0) + t012.z * tent(3.0) + t345.x * tent(2.0) +
            t345.y * tent(1.0) + t345.z * tent(0.0) + tent(6.0);
  color = vec4(mix(ink, paper, c), 1.0);
}
