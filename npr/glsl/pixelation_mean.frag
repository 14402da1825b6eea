// Pixelation pass 1 (pixelation.h, PixelationMean): one fragment per block, the mean of
// the block's texels that lie inside the image.
uniform sampler2D image;
out vec4 color;

void main() {
  ivec2 size = textureSize(image, 0);
  ivec2 b = ivec2(gl_FragCoord.xy) * pixelSize;  // the block's lower-left pixel
  vec4 sum = vec4(0.0);
  float count = 0.0;
  for (int j = 0; j < pixelSize; ++j)
    for (int i = 0; i < pixelSize; ++i)
      if (all(lessThan(b + ivec2(i, j), size))) {
        sum += texelFetch(image, b + ivec2(i, j), 0);
        count += 1.0;
      }
  color = sum / max(count, 1.0);
}
