// Outlines (outline.h): the silhouette edges (a front-facing triangle against a
// back-facing neighbour), border edges and crease edges, as line strips.
layout(triangles_adjacency) in;
layout(line_strip, max_vertices = 6) out;
uniform bool orthographic;
in vec3 pe[];

void EmitLine(int a, int b) {
  gl_Position = gl_in[a].gl_Position;
  EmitVertex();
  gl_Position = gl_in[b].gl_Position;
  EmitVertex();
  EndPrimitive();
}

void main() {
  vec3 ps[6];
  for (int i = 0; i < 6; ++i) ps[i] = pe[i];
  // c: towards the eye from the triangle's centre; orthographic: +z for every triangle.
  vec3 c = orthographic ? vec3(0.0, 0.0, 1.0) : -(ps[0] + ps[2] + ps[4]) / 3.0;
  vec3 N024 = cross(ps[2] - ps[0], ps[4] - ps[0]);
  bool front = dot(N024, c) > 0.0;
  float cos_crease = creases ? cos(radians(crease_angle)) : 1.0;
  for (int e = 0; e < 6; e += 2) {
    int a = e, b = (e + 2) % 6, adj = e + 1, own = (e + 4) % 6;
    // The adjacency builder's border rule: the adjacent vertex is our own third corner.
    if (ps[adj] == ps[own]) {
      if (borders) EmitLine(a, b);
      continue;
    }
    // The neighbour across a -> b, in its own counter-clockwise order (a, adj, b).
    vec3 Nadj = cross(ps[adj] - ps[a], ps[b] - ps[a]);
    vec3 cadj = orthographic ? c : -(ps[a] + ps[adj] + ps[b]) / 3.0;
    bool adj_front = dot(Nadj, cadj) > 0.0;
    if (front && !adj_front) {
      EmitLine(a, b);  // silhouette: emitted by its front-facing side only
    } else if (creases && front && adj_front) {
      // Both faces see the edge; the one whose edge runs "forward" draws it.
      vec3 pa = ps[a], pb = ps[b];
      bool forward = pa.x != pb.x ? pa.x < pb.x : pa.y != pb.y ? pa.y < pb.y : pa.z < pb.z;
      float l = length(N024) * length(Nadj);
      if (forward && l > 0.0 && dot(N024, Nadj) < cos_crease * l) EmitLine(a, b);
    }
  }
}
