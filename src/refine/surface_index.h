// Exact nearest-neighbour search over an object's surface points (a k-d tree): what refinement
// pairs each measured point with, and what the splat footprint's spacing estimate reads.
#pragma once
#include <Eigen/Core>
#include <limits>
#include <vector>

namespace vkpose {

struct SurfaceNearest {
  int index = -1;  // into the points the index was built from; -1 = none (empty, or none within the bound)
  double squared_distance = std::numeric_limits<double>::infinity();
};

class SurfaceIndex {
 public:
  explicit SurfaceIndex(const std::vector<Eigen::Vector3f>& points);

  size_t size() const { return by_index_.size(); }

  // The point nearest to `q` (ties: the lower index), if its squared distance is at most
  // `max_squared_distance`. `hint` (a likely answer, e.g. the previous iteration's) only makes the
  // search faster; the answer is the same without it.
  SurfaceNearest nearest(const Eigen::Vector3f& q,
                         double max_squared_distance = std::numeric_limits<double>::infinity(),
                         int hint = -1) const;
  // The point nearest to point `i` other than `i` itself.
  SurfaceNearest nearest_other(int i) const;

 private:
  struct Node {
    int axis = -1;  // -1: a leaf holding tree_points_[begin, end)
    float split = 0;
    int begin = 0, end = 0;
    int right = 0;  // the left child is the next node
  };
  struct Best {
    int index;
    double squared_distance;
    int excluded;  // the point nearest_other skips, else -1
  };

  int build(std::vector<int>& order, int begin, int end);
  void search(int node, const Eigen::Vector3f& q, Best& best, Eigen::Vector3d& offset) const;

  std::vector<Eigen::Vector3f> by_index_;     // the input points
  std::vector<Eigen::Vector3f> tree_points_;  // the same, in leaf order (contiguous per leaf)
  std::vector<int> tree_index_;               // leaf order -> input index
  std::vector<Node> nodes_;
};

}  // namespace vkpose
