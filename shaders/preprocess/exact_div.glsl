// div_rn(n, d): the IEEE round-to-nearest-even quotient n / d. GLSL's '/' may be 2.5 ulp off
// (and compilers turn division by a constant into a multiply), but parity with numpy needs the
// exact float32 quotient wherever the reference divides: depth units, 1/|n|, degrees and the
// angle-scale factor. Integer long division of the 24-bit significands, 27 quotient bits plus a
// sticky remainder. Valid for finite n and a normal, nonzero d, with a normal (or zero) result.
float div_rn(float n, float d) {
  if (n == 0.0) return 0.0;
  const uint bn = floatBitsToUint(n), bd = floatBitsToUint(d);
  const uint a = (bn & 0x7FFFFFu) | 0x800000u, b = (bd & 0x7FFFFFu) | 0x800000u;
  const int e = int((bn >> 23) & 0xFFu) - int((bd >> 23) & 0xFFu);
  uint q = 0u, r = a;  // a / b lies in (0.5, 2): q = floor(a / b * 2^26) in [2^25, 2^27)
  [[unroll]] for (int i = 0; i < 27; ++i) {
    q <<= 1;
    if (r >= b) {
      r -= b;
      q |= 1u;
    }
    r <<= 1;
  }
  const uint shift = q >= (1u << 26) ? 3u : 2u;  // keep 24 significant bits
  uint mant = q >> shift;
  const uint rest = q & ((1u << shift) - 1u), half_ulp = 1u << (shift - 1u);
  if (rest > half_ulp || (rest == half_ulp && (r != 0u || (mant & 1u) != 0u))) mant += 1u;
  const float mag = ldexp(float(mant), e + int(shift) - 26);
  return ((bn ^ bd) & 0x80000000u) != 0u ? -mag : mag;
}
