// Pixelation pass 2 (pixelation.h, PixelationUpscale): every pixel shows its block's mean.
uniform sampler2D means;
out vec4 color;
void main() { color = texelFetch(means, ivec2(gl_FragCoord.xy) / pixelSize, 0); }
