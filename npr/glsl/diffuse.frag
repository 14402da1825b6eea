// Diffuse (diffuse.h): Lambert's cosine law with an ambient floor.
vec4 fragment(vec3 n, vec3 e, vec3 diffuse) {
  vec3 l = light();
  vec3 nn = normalize(n);
  float i = max(dot(l, nn), 0.0);
  vec3 c = diffuse * (ambient + (1.0 - ambient) * i);
  return vec4(c, 1.0);
}
