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

std::vector<double> ref_window_attention(const std::vector<double>& qkv_tokens, const std::vector<float>& qkv_pad,
                                         const std::vector<float>& table, int h, int w, int C, int heads, int ws,
                                         int shift, double mask_value) {
  const int hp = (h + ws - 1) / ws * ws, wp = (w + ws - 1) / ws * ws, hd = C / heads, span = 2 * ws - 1;
  // 1. pad with zero tokens (whose q, k, v are the projection's bias); 2. roll by -shift
  std::vector<double> grid(size_t(hp) * wp * 3 * C);
  for (int r = 0; r < hp; ++r)
    for (int c = 0; c < wp; ++c)
      for (int k = 0; k < 3 * C; ++k)
        grid[(size_t(r) * wp + c) * 3 * C + k] = r < h && c < w ? qkv_tokens[(size_t(r) * w + c) * 3 * C + k] : qkv_pad[k];
  std::vector<double> rolled(grid.size());
  for (int r = 0; r < hp; ++r)
    for (int c = 0; c < wp; ++c)
      for (int k = 0; k < 3 * C; ++k)
        rolled[(size_t(r) * wp + c) * 3 * C + k] = grid[(size_t((r + shift) % hp) * wp + (c + shift) % wp) * 3 * C + k];
  // region labels of the shifted grid
  auto label = [&](int v, int n) { return v < n - ws ? 0 : (v < n - shift ? 1 : 2); };
  std::vector<double> out_rolled(size_t(hp) * wp * C, 0.0);
  const int n = ws * ws;
  for (int wy = 0; wy < hp / ws; ++wy)
    for (int wx = 0; wx < wp / ws; ++wx) {
      // qkv of the window's tokens
      std::vector<double> qkv(size_t(n) * 3 * C);
      for (int a = 0; a < n; ++a) {
        const int r = wy * ws + a / ws, c = wx * ws + a % ws;
        for (int o = 0; o < 3 * C; ++o) qkv[size_t(a) * 3 * C + o] = rolled[(size_t(r) * wp + c) * 3 * C + o];
      }
      for (int hh = 0; hh < heads; ++hh)
        for (int a = 0; a < n; ++a) {
          std::vector<double> sc(n);
          double mx = -1e300;
          for (int b = 0; b < n; ++b) {
            double s = 0;
            for (int d = 0; d < hd; ++d)
              s += qkv[size_t(a) * 3 * C + hh * hd + d] / std::sqrt(double(hd)) * qkv[size_t(b) * 3 * C + C + hh * hd + d];
            int idx = (a / ws - b / ws + ws - 1) * span + (a % ws - b % ws + ws - 1);
            s += table[size_t(idx) * heads + hh];
            if (shift) {
              int ra = 3 * label(wy * ws + a / ws, hp) + label(wx * ws + a % ws, wp);
              int rb = 3 * label(wy * ws + b / ws, hp) + label(wx * ws + b % ws, wp);
              if (ra != rb) s += mask_value;
            }
            sc[b] = s;
            mx = std::max(mx, s);
          }
          double sum = 0;
          for (double& s : sc) sum += (s = std::exp(s - mx));
          const int r = wy * ws + a / ws, c = wx * ws + a % ws;
          for (int d = 0; d < hd; ++d) {
            double o = 0;
            for (int b = 0; b < n; ++b) o += sc[b] / sum * qkv[size_t(b) * 3 * C + 2 * C + hh * hd + d];
            out_rolled[(size_t(r) * wp + c) * C + hh * hd + d] = o;
          }
        }
    }
  // 5. roll back and crop
  std::vector<double> out(size_t(h) * w * C);
  for (int r = 0; r < hp; ++r)
    for (int c = 0; c < wp; ++c) {
      int orow = (r + shift) % hp, ocol = (c + shift) % wp;
      if (orow >= h || ocol >= w) continue;
      for (int k = 0; k < C; ++k) out[(size_t(orow) * w + ocol) * C + k] = out_rolled[(size_t(r) * wp + c) * C + k];
    }
  return out;
}

std::vector<double> ref_shift_window_msa(const std::vector<float>& x, const std::vector<float>& wqkv,
                                         const std::vector<float>& bqkv, const std::vector<float>& table, int h, int w,
                                         int C, int heads, int ws, int shift, double mask_value) {
  std::vector<double> qkv(size_t(h) * w * 3 * C);
  for (int t = 0; t < h * w; ++t)
    for (int o = 0; o < 3 * C; ++o) {
      double s = bqkv[o];
      for (int k = 0; k < C; ++k) s += double(x[size_t(t) * C + k]) * wqkv[size_t(k) * 3 * C + o];
      qkv[size_t(t) * 3 * C + o] = s;
    }
  return ref_window_attention(qkv, bqkv, table, h, w, C, heads, ws, shift, mask_value);
}

std::vector<double> ref_resize(const std::vector<float>& x, int h, int w, int c, int oh, int ow) {
  std::vector<double> y(size_t(oh) * ow * c);
  auto src = [](double scale, int d) { return std::max(scale * (d + 0.5) - 0.5, 0.0); };
  for (int oy = 0; oy < oh; ++oy)
    for (int ox = 0; ox < ow; ++ox) {
      double sy = src(double(h) / oh, oy), sx = src(double(w) / ow, ox);
      int y0 = int(sy), x0 = int(sx), y1 = std::min(y0 + 1, h - 1), x1 = std::min(x0 + 1, w - 1);
      double ly = sy - y0, lx = sx - x0;
      for (int k = 0; k < c; ++k) {
        auto at = [&](int yy, int xx) { return double(x[(size_t(yy) * w + xx) * c + k]); };
        y[(size_t(oy) * ow + ox) * c + k] =
            (1 - ly) * ((1 - lx) * at(y0, x0) + lx * at(y0, x1)) + ly * ((1 - lx) * at(y1, x0) + lx * at(y1, x1));
      }
    }
  return y;
}

std::vector<double> ref_adaptive_avg_pool(const std::vector<float>& x, int h, int w, int c, int oh, int ow) {
  std::vector<double> out;
  for (int i = 0; i < oh; ++i)
    for (int j = 0; j < ow; ++j)
      for (int k = 0; k < c; ++k) {
        const int y0 = i * h / oh, y1 = ((i + 1) * h + oh - 1) / oh, x0 = j * w / ow, x1 = ((j + 1) * w + ow - 1) / ow;
        double sum = 0;
        for (int yy = y0; yy < y1; ++yy)
          for (int xx = x0; xx < x1; ++xx) sum += x[(size_t(yy) * w + xx) * c + k];
        out.push_back(sum / ((y1 - y0) * (x1 - x0)));
      }
  return out;
}

std::vector<double> ref_patch_merge(const std::vector<float>& x, int h, int w, int c) {
  const int oh = (h + 1) / 2, ow = (w + 1) / 2;
  std::vector<double> out(size_t(oh) * ow * 4 * c);
  for (int i = 0; i < oh; ++i)
    for (int j = 0; j < ow; ++j)
      for (int k = 0; k < c; ++k)
        for (int di = 0; di < 2; ++di)
          for (int dj = 0; dj < 2; ++dj) {
            const int yy = 2 * i + di, xx = 2 * j + dj;
            out[(size_t(i) * ow + j) * 4 * c + 4 * k + 2 * di + dj] = (yy < h && xx < w) ? x[(size_t(yy) * w + xx) * c + k] : 0.0;
          }
  return out;
}

}  // namespace vkpose::test
