// Exact nearest-neighbour distances among 3-D points (a k-d tree), for ADD-S / ADI.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace vkpose {

class NearestNeighbour3d {
 public:
  explicit NearestNeighbour3d(std::vector<Eigen::Vector3d> points);
  // Euclidean distance from q to the nearest stored point (there must be at least one).
  double distance(const Eigen::Vector3d& q) const;

 private:
  struct Node {
    int begin, end;        // leaf: points [begin, end); inner: split point at `begin`
    int axis = -1;         // -1 = leaf
    int left = -1, right = -1;
  };
  int build(int begin, int end);
  void search(int node, const Eigen::Vector3d& q, double& best2) const;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Node> nodes_;
};

}  // namespace vkpose
