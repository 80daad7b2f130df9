// Activation functions shared by the GEMM epilogue and the elementwise kernel.
// ACT_* values are the `act` specialization constants of those shaders.
#define ACT_NONE 0
#define ACT_RELU 1
#define ACT_LEAKY_RELU 2
#define ACT_GELU 3

// erf by Abramowitz & Stegun 7.1.26 (|error| <= 1.5e-7): GLSL has no erf, and PyTorch's
// nn.GELU() default is the exact erf form, not the tanh approximation.
vec4 erf_approx(vec4 x) {
  vec4 s = sign(x);
  vec4 a = abs(x);
  vec4 t = 1.0 / (1.0 + 0.3275911 * a);
  vec4 poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
  return s * (1.0 - poly * exp(-a * a));
}

// ACT_NONE, ACT_RELU or ACT_LEAKY_RELU: cheap enough to choose at run time.
vec4 activate_piecewise_linear(vec4 v, int act, float alpha) {
  if (act == ACT_RELU) return max(v, vec4(0.0));
  if (act == ACT_LEAKY_RELU) return mix(v * alpha, v, greaterThanEqual(v, vec4(0.0)));
  return v;
}

vec4 activate(vec4 v, int act, float alpha) {
  if (act == ACT_GELU) return 0.5 * v * (1.0 + erf_approx(v * 0.70710678118654752));
  return activate_piecewise_linear(v, act, alpha);
}
