// The G-buffer under Sobel on normals or depth (gbuffer.h): the eye-space unit normal, and
// the distance to the eye in units of depth_scale.
uniform float depth_scale;
in vec3 n, e, diffuse;
out vec4 gbuffer;

void main() {
  // Orthographic: the distance along the view direction (e points at the eye plane).
  float distance = orthographic ? e.z : length(e);
  gbuffer = vec4(normalize(n), distance * depth_scale);
}
