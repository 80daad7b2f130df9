#include "src/pose/mean_shift.h"
#pragma GCC diagnostic ignored "-Wpsabi"  // 8-lane vectors are internal, never passed across ABIs

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "core/error.h"

namespace vkpose {
namespace {

constexpr int kLanes = 8;
typedef float f8 __attribute__((vector_size(32)));
typedef int32_t i8 __attribute__((vector_size(32)));

[[gnu::always_inline]] inline int32_t bits(float v) { return std::bit_cast<int32_t>(v); }
[[gnu::always_inline]] inline i8 bits(const f8& v) { return reinterpret_cast<i8>(v); }
[[gnu::always_inline]] inline float from_bits(int32_t v) { return std::bit_cast<float>(v); }
[[gnu::always_inline]] inline f8 from_bits(const i8& v) { return reinterpret_cast<f8>(v); }

// exp(x) for x <= 0 (Cephes expf polynomial, ≤ 2 ulp); exactly 0 below -87.33, where expf is
// subnormal: such a weight cannot change a sum that already holds the point's own weight 1.
constexpr float kExpMin = -87.33f;
template <typename T, typename I>
[[gnu::always_inline]] inline T exp_nonpositive(const T& x_in) {
  T x = x_in;
  const T lo = x < kExpMin ? T{} + 1 : T{} + 0;  // scalar: 1/0; vector: per-lane
  x = x < kExpMin ? T{} + kExpMin : x;
  // round(x·log2e) with the 1.5·2^23 trick: the low mantissa bits of t hold n.
  const T magic = T{} + 12582912.0f;
  const T t = x * 1.44269504088896341f + magic;
  const T n = t - magic;
  T r = x - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  const T z = r * r;
  T y = T{} + 1.9875691500e-4f;
  y = y * r + 1.3981999507e-3f;
  y = y * r + 8.3334519073e-3f;
  y = y * r + 4.1665795894e-2f;
  y = y * r + 1.6666665459e-1f;
  y = y * r + 5.0000001201e-1f;
  y = y * z + r + 1.0f;
  const I e = (bits(t) - bits(magic) + 127) << 23;
  y = y * from_bits(e);
  return lo != 0 ? T{} + 0 : y;
}

[[gnu::always_inline]] inline float kernel(float d2, float k) { return exp_nonpositive<float, int32_t>(d2 * k); }
[[gnu::always_inline]] inline f8 kernel(const f8& d2, float k) { return exp_nonpositive<f8, i8>(d2 * k); }

[[gnu::always_inline]] inline f8 load(const float* p) {
  f8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void store(float* p, const f8& v) { std::memcpy(p, &v, sizeof v); }
[[gnu::always_inline]] inline float hsum(const f8& v) {
  float s = 0;
  for (int l = 0; l < kLanes; ++l) s += v[l];
  return s;
}

// Structure-of-arrays point set, padded to a multiple of kLanes with far-away points whose
// weight is exactly 0.
struct Soa {
  int m = 0, padded = 0;
  std::vector<float> x, y, z;
  explicit Soa(int m_) : m(m_), padded((m_ + kLanes - 1) / kLanes * kLanes + kLanes) {
    x.assign(padded, 1e18f);
    y.assign(padded, 1e18f);
    z.assign(padded, 1e18f);
  }
};

// One blurring step: out = weighted means of all points of `c`. Returns the largest move.
#if defined(__x86_64__) && !defined(__AVX2__) && defined(__GNUC__) && !defined(__clang__)  // runtime AVX2 dispatch
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
float shift_step(const Soa& c, Soa& out, std::vector<float>& sx, std::vector<float>& sy, std::vector<float>& sz,
                 std::vector<float>& sw, float k) {
  const int m = c.m;
  std::fill(sx.begin(), sx.end(), 0.f);
  std::fill(sy.begin(), sy.end(), 0.f);
  std::fill(sz.begin(), sz.end(), 0.f);
  std::fill(sw.begin(), sw.end(), 0.f);
  float max_shift2 = 0;
  for (int i = 0; i < m; ++i) {
    const float xi = c.x[i], yi = c.y[i], zi = c.z[i];
    float ax = xi, ay = yi, az = zi, aw = 1.f;  // the point itself: weight exp(0) = 1
    int j = i + 1;
    const int head_end = std::min(m, (j + kLanes - 1) / kLanes * kLanes);
    for (; j < head_end; ++j) {
      const float dx = c.x[j] - xi, dy = c.y[j] - yi, dz = c.z[j] - zi;
      const float w = kernel(dx * dx + dy * dy + dz * dz, k);
      ax += w * c.x[j], ay += w * c.y[j], az += w * c.z[j], aw += w;
      sx[j] += w * xi, sy[j] += w * yi, sz[j] += w * zi, sw[j] += w;
    }
    if (j < m) {
      f8 vx{}, vy{}, vz{}, vw{};
      for (; j < m; j += kLanes) {
        const f8 cx = load(&c.x[j]), cy = load(&c.y[j]), cz = load(&c.z[j]);
        const f8 dx = cx - xi, dy = cy - yi, dz = cz - zi;
        const f8 w = kernel(dx * dx + dy * dy + dz * dz, k);
        vx += w * cx, vy += w * cy, vz += w * cz, vw += w;
        store(&sx[j], load(&sx[j]) + w * xi);
        store(&sy[j], load(&sy[j]) + w * yi);
        store(&sz[j], load(&sz[j]) + w * zi);
        store(&sw[j], load(&sw[j]) + w);
      }
      ax += hsum(vx), ay += hsum(vy), az += hsum(vz), aw += hsum(vw);
    }
    // Row i is complete: the pairs j < i were added into s[i] by the earlier rows.
    ax += sx[i], ay += sy[i], az += sz[i], aw += sw[i];
    const float nx = ax / aw, ny = ay / aw, nz = az / aw;
    const float ex = nx - xi, ey = ny - yi, ez = nz - zi;
    max_shift2 = std::max(max_shift2, ex * ex + ey * ey + ez * ez);
    out.x[i] = nx, out.y[i] = ny, out.z[i] = nz;
  }
  return std::sqrt(max_shift2);
}

// Number of points strictly closer than bw to each point (distances as float sqrt, like torch).
#if defined(__x86_64__) && !defined(__AVX2__) && defined(__GNUC__) && !defined(__clang__)  // runtime AVX2 dispatch
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void neighbour_counts(const Soa& c, float d2_max, std::vector<int>& counts) {
  counts.assign(c.m, 0);
  for (int i = 0; i < c.m; ++i) {
    const float xi = c.x[i], yi = c.y[i], zi = c.z[i];
    i8 n{};
    for (int j = 0; j < c.m; j += kLanes) {
      const f8 dx = load(&c.x[j]) - xi, dy = load(&c.y[j]) - yi, dz = load(&c.z[j]) - zi;
      n -= (dx * dx + dy * dy + dz * dz) <= d2_max;  // true lanes are -1
    }
    for (int l = 0; l < kLanes; ++l) counts[i] += n[l];
  }
}

}  // namespace

MeanShiftResult mean_shift(const float* points, int M, const MeanShiftOptions& options) {
  MeanShiftResult r;
  if (M <= 0) return r;
  const float bw = options.bandwidth;
  if (!(bw > 0) || !std::isfinite(bw * bw))  // else the loops below never end
    throw Error("MeanShift bandwidth must be a positive finite number, got " + std::to_string(bw));
  const float k = -0.5f / (bw * bw);
  Soa c(M), next(M);
  for (int i = 0; i < M; ++i) c.x[i] = points[3 * i], c.y[i] = points[3 * i + 1], c.z[i] = points[3 * i + 2];
  std::vector<float> sx(c.padded), sy(c.padded), sz(c.padded), sw(c.padded);
  const float stop = bw * 1e-3f;
  while (true) {
    ++r.iterations;
    const float shift = shift_step(c, next, sx, sy, sz, sw, k);
    std::swap(c, next);
    if (shift < stop || r.iterations > options.max_iter) break;
  }
  // d < bw with d = sqrtf(d2)  <=>  d2 <= d2_max, the largest float whose sqrtf is below bw.
  float d2_max = bw * bw;
  while (std::sqrt(d2_max) >= bw) d2_max = std::nextafter(d2_max, 0.f);
  while (std::sqrt(std::nextafter(d2_max, 1.f)) < bw) d2_max = std::nextafter(d2_max, 1.f);
  std::vector<int> counts;
  neighbour_counts(c, d2_max, counts);
  r.mode_index = int(std::max_element(counts.begin(), counts.end()) - counts.begin());
  const int b = r.mode_index;
  r.mode = {c.x[b], c.y[b], c.z[b]};
  r.inliers.resize(M);
  for (int j = 0; j < M; ++j) {
    const float dx = c.x[j] - c.x[b], dy = c.y[j] - c.y[b], dz = c.z[j] - c.z[b];
    r.inliers[j] = (dx * dx + dy * dy + dz * dz) <= d2_max;
    r.inlier_count += r.inliers[j];
  }
  return r;
}

MeanShiftResult mean_shift(const std::vector<Eigen::Vector3f>& points, const MeanShiftOptions& options) {
  return mean_shift(points.empty() ? nullptr : points[0].data(), int(points.size()), options);
}

}  // namespace vkpose
