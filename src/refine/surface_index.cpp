#include "src/refine/surface_index.h"

#include <algorithm>
#include <climits>
#include <numeric>

namespace vkpose {
namespace {

constexpr int kLeafSize = 8;

// In double, so that equal float distances are rare and the ordering matches a double brute force.
double squared_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double dx = double(a.x()) - b.x(), dy = double(a.y()) - b.y(), dz = double(a.z()) - b.z();
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

SurfaceIndex::SurfaceIndex(const std::vector<Eigen::Vector3f>& points) : by_index_(points) {
  if (points.empty()) return;
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  nodes_.reserve(2 * points.size() / kLeafSize + 1);
  build(order, 0, int(order.size()));
  tree_index_ = order;
  tree_points_.resize(order.size());
  for (size_t i = 0; i < order.size(); ++i) tree_points_[i] = points[size_t(order[i])];
}

// Splits at the median of the widest axis; points equal to the split value may land on either side,
// which the search allows for (it visits a cell that is not farther than the best, ties included).
int SurfaceIndex::build(std::vector<int>& order, int begin, int end) {
  const int id = int(nodes_.size());
  nodes_.emplace_back();
  if (end - begin <= kLeafSize) {
    nodes_[size_t(id)].begin = begin, nodes_[size_t(id)].end = end;
    return id;
  }
  Eigen::Vector3f lo = by_index_[size_t(order[size_t(begin)])], hi = lo;
  for (int i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(by_index_[size_t(order[size_t(i)])]);
    hi = hi.cwiseMax(by_index_[size_t(order[size_t(i)])]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](int a, int b) { return by_index_[size_t(a)][axis] < by_index_[size_t(b)][axis]; });
  const float split = by_index_[size_t(order[size_t(mid)])][axis];
  build(order, begin, mid);  // the left child is id + 1
  const int right = build(order, mid, end);
  Node& node = nodes_[size_t(id)];
  node.axis = axis, node.split = split, node.right = right;
  return id;
}

// `offset`: per axis, how far q lies outside the current cell (0 inside). The cell's squared
// distance is summed in the same order as a point's, so rounding never makes it exceed the
// distance of a point inside: pruning stays exact, ties included.
void SurfaceIndex::search(int node_id, const Eigen::Vector3f& q, Best& best, Eigen::Vector3d& offset) const {
  const Node& node = nodes_[size_t(node_id)];
  if (node.axis < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const double d2 = squared_distance(q, tree_points_[size_t(i)]);
      const int index = tree_index_[size_t(i)];
      if ((d2 < best.squared_distance || (d2 == best.squared_distance && index < best.index)) &&
          index != best.excluded)
        best = {index, d2, best.excluded};
    }
    return;
  }
  const double diff = double(q[node.axis]) - node.split;
  const int near_child = diff <= 0 ? node_id + 1 : node.right;
  const int far_child = diff <= 0 ? node.right : node_id + 1;
  search(near_child, q, best, offset);
  const double kept = offset[node.axis];
  offset[node.axis] = diff;
  if (offset.x() * offset.x() + offset.y() * offset.y() + offset.z() * offset.z() <= best.squared_distance)
    search(far_child, q, best, offset);
  offset[node.axis] = kept;
}

SurfaceNearest SurfaceIndex::nearest(const Eigen::Vector3f& q, double max_squared_distance, int hint) const {
  if (nodes_.empty()) return {};
  // INT_MAX: "no candidate yet", so that a point exactly at the bound still wins the tie.
  Best best{INT_MAX, max_squared_distance, -1};
  if (hint >= 0 && size_t(hint) < by_index_.size()) {
    const double d2 = squared_distance(q, by_index_[size_t(hint)]);
    if (d2 <= max_squared_distance) best = {hint, d2, -1};
  }
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  search(0, q, best, offset);
  if (best.index == INT_MAX) return {};
  return {best.index, best.squared_distance};
}

SurfaceNearest SurfaceIndex::nearest_other(int i) const {
  if (i < 0 || size_t(i) >= by_index_.size()) return {};
  Best best{INT_MAX, std::numeric_limits<double>::infinity(), i};
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  search(0, by_index_[size_t(i)], best, offset);
  if (best.index == INT_MAX) return {};
  return {best.index, best.squared_distance};
}

}  // namespace vkpose
