#include "tests/reference_pose.h"

#include <cmath>

namespace vkpose::test {

ReferenceMeanShift reference_mean_shift(const std::vector<Eigen::Vector3f>& points, double bw, int max_iter) {
  const size_t M = points.size();
  std::vector<Eigen::Vector3d> c(M), next(M);
  for (size_t i = 0; i < M; ++i) c[i] = points[i].cast<double>();
  ReferenceMeanShift r;
  while (true) {
    ++r.iterations;
    double shift = 0;
    for (size_t i = 0; i < M; ++i) {
      Eigen::Vector3d num = Eigen::Vector3d::Zero();
      double den = 0;
      for (size_t j = 0; j < M; ++j) {
        const double d = (c[i] - c[j]).norm();
        const double w = std::exp(-0.5 * (d / bw) * (d / bw)) / (bw * std::sqrt(2 * M_PI));
        num += w * c[j];
        den += w;
      }
      next[i] = num / den;
      shift = std::max(shift, (next[i] - c[i]).norm());
    }
    c.swap(next);
    if (shift < bw * 1e-3 || r.iterations > max_iter) break;
  }
  size_t best = 0;
  int best_count = -1;
  for (size_t i = 0; i < M; ++i) {
    int n = 0;
    for (size_t j = 0; j < M; ++j) n += (c[i] - c[j]).norm() < bw;
    if (n > best_count) best_count = n, best = i;
  }
  r.mode = c[best];
  for (size_t j = 0; j < M; ++j) r.inliers.push_back((c[best] - c[j]).norm() < bw);
  return r;
}

}  // namespace vkpose::test
