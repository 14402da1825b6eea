// The rim light (rim.h, rim_light): used by rim and by toon.
float rim_light(vec3 ee, vec3 nn, float rimLight) {
  float rimLightIntensity = max(1.0 - dot(ee, nn), 0.0);
  return smoothstep(rimLight, rimLight + 0.1, rimLightIntensity);
}
