// Toon shading (toon.h): the diffuse term in num_divisions bands, the highlight, the rim.
vec4 fragment(vec3 n, vec3 e, vec3 diffuse) {
  vec3 nn = normalize(n);
  vec3 ee = eye_direction(e);
  vec3 l = light();
  float i = max(0.0, dot(l, nn));
  vec3 spec = seed_specular(l, ee, nn, i, specular, shininess);
  float rimLightIntensity = rim ? rim_light(ee, nn, rimLight) : 0.0;
  float division = 1.0 / float(num_divisions);
  i = ceil((i + 0.00001) * float(num_divisions)) * division;
  return vec4(diffuse * i + rimColor * rimLightIntensity + spec, 1.0);
}
