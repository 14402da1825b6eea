// Every post pass draws one triangle that covers the viewport (the CPU's Renderer::post).
void main() {
  vec2 corner = vec2[](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0))[gl_VertexID];
  gl_Position = vec4(corner, 0.0, 1.0);
}
