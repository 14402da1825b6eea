// Rim lighting (rim.h): the diffuse surface plus light that wraps the outline.
vec4 fragment(vec3 n, vec3 e, vec3 diffuse) {
  vec3 l = light();
  vec3 nn = normalize(n);
  vec3 ee = eye_direction(e);
  float i = max(dot(l, nn), 0.0);
  float rim = rim_light(ee, nn, rimLight);
  vec3 c = diffuse * (ambient + (1.0 - ambient) * i) + rimColor * rim;
  return vec4(c, 1.0);
}
