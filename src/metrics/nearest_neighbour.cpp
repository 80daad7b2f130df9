#include "src/metrics/nearest_neighbour.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace vkpose {

constexpr int kLeafSize = 8;

NearestNeighbour3d::NearestNeighbour3d(std::vector<Eigen::Vector3d> points) : points_(std::move(points)) {
  if (points_.empty()) throw Error("NearestNeighbour3d: no points");
  build(0, int(points_.size()));
}

int NearestNeighbour3d::build(int begin, int end) {
  const int id = int(nodes_.size());
  nodes_.push_back({begin, end});
  if (end - begin <= kLeafSize) return id;
  Eigen::Vector3d lo = points_[begin], hi = points_[begin];
  for (int i = begin; i < end; ++i) lo = lo.cwiseMin(points_[i]), hi = hi.cwiseMax(points_[i]);
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(points_.begin() + begin, points_.begin() + mid, points_.begin() + end,
                   [axis](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a[axis] < b[axis]; });
  // The split point sits at `mid`; left holds [begin, mid), right (mid, end).
  std::swap(points_[begin], points_[mid]);
  const int left = build(begin + 1, mid + 1);
  const int right = build(mid + 1, end);
  nodes_[id].axis = axis;
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void NearestNeighbour3d::search(int node, const Eigen::Vector3d& q, double& best2) const {
  const Node& n = nodes_[node];
  if (n.axis < 0) {
    for (int i = n.begin; i < n.end; ++i) best2 = std::min(best2, (points_[i] - q).squaredNorm());
    return;
  }
  const Eigen::Vector3d& s = points_[n.begin];
  best2 = std::min(best2, (s - q).squaredNorm());
  const double diff = q[n.axis] - s[n.axis];
  const int near = diff < 0 ? n.left : n.right, far = diff < 0 ? n.right : n.left;
  search(near, q, best2);
  if (diff * diff < best2) search(far, q, best2);
}

double NearestNeighbour3d::distance(const Eigen::Vector3d& q) const {
  double best2 = std::numeric_limits<double>::infinity();
  search(0, q, best2);
  return std::sqrt(best2);
}

}  // namespace vkpose
