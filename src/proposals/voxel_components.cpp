#include "src/proposals/voxel_components.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace vkpose {
namespace {

constexpr int64_t kKeyBias = int64_t(1) << 20;  // 21 bits per axis

int64_t pack(int64_t x, int64_t y, int64_t z) { return ((x + kKeyBias) << 42) | ((y + kKeyBias) << 21) | (z + kKeyBias); }

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];  // path halving
  return i;
}

}  // namespace

VoxelComponents voxel_components(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  VoxelComponents out;
  double largest = 0;
  for (const Eigen::Vector3f& p : points) largest = std::max(largest, double(p.cwiseAbs().maxCoeff()));
  out.voxel_m = std::max(voxel_m, largest / double(int64_t(1) << 19));
  if (points.empty() || !(out.voxel_m > 0)) return out;

  std::unordered_map<int64_t, int> index;  // packed key -> voxel
  std::vector<Eigen::Vector3i> cells;
  index.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3i c = (p.cast<double>() / out.voxel_m).array().floor().cast<int>();
    const auto [it, added] = index.try_emplace(pack(c.x(), c.y(), c.z()), int(out.voxels.size()));
    if (added) out.voxels.emplace_back(), cells.push_back(c);
    Voxel& v = out.voxels[size_t(it->second)];
    v.mean += p.cast<double>();
    ++v.count;
  }
  for (Voxel& v : out.voxels) v.mean /= double(v.count);

  out.neighbour_start.reserve(cells.size() + 1);
  out.neighbour_start.push_back(0);
  for (const Eigen::Vector3i& c : cells) {
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const auto it = index.find(pack(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it != index.end()) out.neighbours.push_back(it->second);
        }
    out.neighbour_start.push_back(int(out.neighbours.size()));
  }

  std::vector<int> parent(out.voxels.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t i = 0; i < cells.size(); ++i)
    for (int k = out.neighbour_start[i]; k < out.neighbour_start[i + 1]; ++k) {
      const int a = find_root(parent, int(i)), b = find_root(parent, out.neighbours[size_t(k)]);
      if (a != b) parent[size_t(std::max(a, b))] = std::min(a, b);
    }
  std::vector<int> component(out.voxels.size(), -1);  // root -> component number, in voxel order
  for (size_t i = 0; i < out.voxels.size(); ++i) {
    int& c = component[size_t(find_root(parent, int(i)))];
    if (c < 0) c = int(out.members.size()), out.members.emplace_back();
    out.members[size_t(c)].push_back(int(i));
  }
  return out;
}

}  // namespace vkpose
