// Support points of a KNN, read through texel buffers bound at 0 and 1 (both views of the same
// [M, C] float rows): RGBA32F for C == 4 (one fetch), R32F for C == 3 (three fetches).
layout(constant_id = 1) const int C = 4;
layout(binding = 0) uniform samplerBuffer support4;
layout(binding = 1) uniform samplerBuffer support1;

vec3 support_point(int s) {
  if (C == 4) return texelFetch(support4, s).xyz;
  return vec3(texelFetch(support1, 3 * s).r, texelFetch(support1, 3 * s + 1).r, texelFetch(support1, 3 * s + 2).r);
}
