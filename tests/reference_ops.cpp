#include "tests/reference_ops.h"

#include <algorithm>
#include <cmath>

namespace vkpose::test {

std::vector<double> ref_matmul(const std::vector<float>& a, const std::vector<float>& b, const std::vector<float>* bias,
                               int64_t M, int64_t N, int64_t K, std::vector<double>* abs_sum) {
  std::vector<double> c(size_t(M * N), 0.0);
  if (abs_sum) abs_sum->assign(size_t(M * N), 0.0);
  for (int64_t m = 0; m < M; ++m)
    for (int64_t n = 0; n < N; ++n) {
      double s = bias ? (*bias)[n] : 0.0, as = bias ? std::abs((*bias)[n]) : 0.0;
      for (int64_t k = 0; k < K; ++k) {
        double p = double(a[m * K + k]) * b[k * N + n];
        s += p;
        as += std::abs(p);
      }
      c[m * N + n] = s;
      if (abs_sum) (*abs_sum)[m * N + n] = as;
    }
  return c;
}

std::vector<double> ref_conv2d(const std::vector<float>& x, const std::vector<float>& w, const std::vector<float>* bias,
                               int64_t H, int64_t W, int64_t Cin, int64_t KH, int64_t KW, int64_t Cout, int stride,
                               int pad, int pad_end, int64_t* OH, int64_t* OW, std::vector<double>* abs_sum) {
  const int64_t oh = (H + pad + pad_end - KH) / stride + 1, ow = (W + pad + pad_end - KW) / stride + 1;
  *OH = oh, *OW = ow;
  std::vector<double> y(size_t(oh * ow * Cout), 0.0);
  if (abs_sum) abs_sum->assign(y.size(), 0.0);
  for (int64_t oy = 0; oy < oh; ++oy)
    for (int64_t ox = 0; ox < ow; ++ox)
      for (int64_t co = 0; co < Cout; ++co) {
        double s = bias ? (*bias)[co] : 0.0, as = bias ? std::abs((*bias)[co]) : 0.0;
        for (int64_t ky = 0; ky < KH; ++ky)
          for (int64_t kx = 0; kx < KW; ++kx) {
            int64_t iy = oy * stride - pad + ky, ix = ox * stride - pad + kx;
            if (iy < 0 || iy >= H || ix < 0 || ix >= W) continue;
            for (int64_t ci = 0; ci < Cin; ++ci) {
              double p = double(x[(iy * W + ix) * Cin + ci]) * w[((ky * KW + kx) * Cin + ci) * Cout + co];
              s += p;
              as += std::abs(p);
            }
          }
        y[(oy * ow + ox) * Cout + co] = s;
        if (abs_sum) (*abs_sum)[(oy * ow + ox) * Cout + co] = as;
      }
  return y;
}

double ref_relu(double x) { return x > 0 ? x : 0; }
double ref_leaky_relu(double x, double slope) { return x >= 0 ? x : x * slope; }
double ref_gelu(double x) { return 0.5 * x * (1.0 + std::erf(x / std::sqrt(2.0))); }

std::vector<double> ref_layer_norm(const std::vector<float>& x, const std::vector<float>& g, const std::vector<float>& b,
                                   int64_t rows, int64_t C, double eps) {
  std::vector<double> y(x.size());
  for (int64_t r = 0; r < rows; ++r) {
    double mean = 0, var = 0;
    for (int64_t c = 0; c < C; ++c) mean += x[r * C + c];
    mean /= double(C);
    for (int64_t c = 0; c < C; ++c) var += (x[r * C + c] - mean) * (x[r * C + c] - mean);
    var /= double(C);
    for (int64_t c = 0; c < C; ++c) y[r * C + c] = (x[r * C + c] - mean) / std::sqrt(var + eps) * g[c] + b[c];
  }
  return y;
}

std::vector<double> ref_softmax(const std::vector<float>& x, int64_t rows, int64_t C) {
  std::vector<double> y(x.size());
  for (int64_t r = 0; r < rows; ++r) {
    double mx = x[r * C];
    for (int64_t c = 1; c < C; ++c) mx = std::max(mx, double(x[r * C + c]));
    double s = 0;
    for (int64_t c = 0; c < C; ++c) s += std::exp(x[r * C + c] - mx);
    for (int64_t c = 0; c < C; ++c) y[r * C + c] = std::exp(x[r * C + c] - mx) / s;
  }
  return y;
}

}  // namespace vkpose::test
