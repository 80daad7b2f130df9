// acos_f32: musl's acosf (fdlibm-derived, < 1 ulp from the exact value), in float32 with every
// operation exact (`precise`, div_rn). GLSL's acos is a low-order polynomial on many drivers
// (Mesa's among them) and the angle image truncates degrees to integer codes, so it needs a
// faithful acos. (numpy's float32 arccos, SVML on AVX-512, is itself up to 2 ulp off, so bit
// parity with the reference is not reachable; the tests state the measured difference.)
// Requires exact_div.glsl.
float acos_r(float z) {
  precise float p = z * (1.6666586697e-01 + z * (-4.2743422091e-02 + z * -8.6563630030e-03));
  precise float q = 1.0 + z * -7.0662963390e-01;
  return div_rn(p, q);
}

float acos_f32(float x) {
  const float pio2_hi = 1.5707962513e+00, pio2_lo = 7.5497894159e-08;
  const float ax = abs(x);
  if (ax >= 1.0) return x > 0.0 ? 0.0 : 2.0 * pio2_hi;  // inputs are clamped to [-1, 1]
  if (ax < 0.5) {
    if (ax <= 1.4901161194e-08) return pio2_hi;  // |x| <= 2^-26
    precise float r = pio2_hi - (x - (pio2_lo - x * acos_r(x * x)));
    return r;
  }
  if (x < 0.0) {
    precise float z = (1.0 + x) * 0.5;
    precise float s = sqrt(z);
    precise float w = acos_r(z) * s - pio2_lo;
    precise float r = 2.0 * (pio2_hi - (s + w));
    return r;
  }
  precise float z = (1.0 - x) * 0.5;
  precise float s = sqrt(z);
  precise float df = uintBitsToFloat(floatBitsToUint(s) & 0xFFFFF000u);
  precise float c = div_rn(z - df * df, s + df);
  precise float w = acos_r(z) * s + c;
  precise float r = 2.0 * (df + w);
  return r;
}
