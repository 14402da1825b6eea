// Gooch shading (gooch.h): cool to warm across the surface, plus the highlight.
vec4 fragment(vec3 n, vec3 e, vec3 diffuse) {
  vec3 nn = normalize(n);
  vec3 ee = eye_direction(e);
  vec3 l = light();
  float diff = dot(l, nn);  // unclamped: faces away are the cool half
  vec3 finalCool = coolColor + diffuse * alpha;
  vec3 finalWarm = warmColor + diffuse * beta;
  float lerp = (1.0 + diff) / 2.0;
  vec3 spec = seed_specular(l, ee, nn, diff, specular, shininess);
  return vec4(finalWarm * lerp + finalCool * (1.0 - lerp) + spec, 1.0);
}
