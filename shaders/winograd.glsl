// Winograd F(4x4, 3x3) transforms (Lavin & Gray): 1-D B^T (6x6) and A^T (4x6), applied to the
// rows and then the columns of a tile. The weight transform G g G^T is done once on the host
// (engine/ops/winograd.cpp).
void winograd_bt(vec4 d[6], out vec4 r[6]) {
  r[0] = 4.0 * d[0] - 5.0 * d[2] + d[4];
  r[1] = -4.0 * (d[1] + d[2]) + d[3] + d[4];
  r[2] = 4.0 * (d[1] - d[2]) - d[3] + d[4];
  r[3] = 2.0 * (d[3] - d[1]) - d[2] + d[4];
  r[4] = 2.0 * (d[1] - d[3]) - d[2] + d[4];
  r[5] = 4.0 * d[1] - 5.0 * d[3] + d[5];
}

void winograd_at(vec4 m[6], out vec4 r[4]) {
  vec4 s12 = m[1] + m[2], d12 = m[1] - m[2], s34 = m[3] + m[4], d34 = m[3] - m[4];
  r[0] = m[0] + s12 + s34;
  r[1] = d12 + 2.0 * d34;
  r[2] = s12 + 4.0 * s34;
  r[3] = d12 + 8.0 * d34 + m[5];
}
