// Outlines (outline.h): the vertex stage passes the eye-space position to the geometry stage.
uniform mat4 PVM, VM;
in vec3 position;
out vec3 pe;  // eye-space position: the eye is at the origin

void main() {
  vec4 p = vec4(position, 1.0);
  pe = vec3(VM * p);
  gl_Position = PVM * p;
}
