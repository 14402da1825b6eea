// Sobel edges (sobel.h): the 3x3 Sobel kernel over the colour or the G-buffer, at clamped
// texel coordinates, thresholded into ink over the shaded image.
uniform sampler2D image;    // the shaded colour
uniform sampler2D gbuffer;  // normal.xyz, distance.w
out vec4 color;

void main() {
  ivec2 size = source == 0 ? textureSize(image, 0) : textureSize(gbuffer, 0);
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec4 n[9];
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      ivec2 q = clamp(p + ivec2(i - 1, j - 1), ivec2(0), size - 1);
      n[3 * j + i] = source == 0 ? texelFetch(image, q, 0) : texelFetch(gbuffer, q, 0);
    }
  if (source == 1) {  // normals: xyz only
    for (int k = 0; k < 9; ++k) n[k].w = 0.0;
  } else if (source == 2) {  // distance: w only
    for (int k = 0; k < 9; ++k) n[k] = vec4(n[k].w, n[k].w, n[k].w, 0.0);
  }
  vec4 sobel_edge_h = n[2] + (n[5] * 2.0) + n[8] - (n[0] + (n[3] * 2.0) + n[6]);
  vec4 sobel_edge_v = n[0] + (n[1] * 2.0) + n[2] - (n[6] + (n[7] * 2.0) + n[8]);
  vec4 s2 = sobel_edge_h * sobel_edge_h + sobel_edge_v * sobel_edge_v;
  vec3 sobel = sqrt(s2.xyz);
  if (overlay) {
    vec4 base = texelFetch(image, p, 0);
    float strength = source == 2 ? sobel.x : length(sobel);
    float inked = step(threshold, strength);
    color = vec4(mix(base.xyz, ink, inked), 1.0);
  } else {
    color = vec4(1.0 - sobel, 1.0);
  }
}
