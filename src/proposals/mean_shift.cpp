#include "src/proposals/mean_shift.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>

namespace vkpose {
namespace {

using Cell = std::tuple<int, int, int>;

Cell cell_of(const Eigen::Vector3d& p, double edge) {
  return {int(std::floor(p.x() / edge)), int(std::floor(p.y() / edge)), int(std::floor(p.z() / edge))};
}

}  // namespace

std::vector<Eigen::Vector3d> mean_shift_modes(const std::vector<Voxel>& voxels, const std::vector<int>& members,
                                              double radius) {
  // An ordered map keeps the seeds, and so the result, independent of hashing.
  std::map<Cell, std::vector<int>> grid;
  for (int i : members) grid[cell_of(voxels[size_t(i)].mean, radius)].push_back(i);

  struct Seed {
    Eigen::Vector3d at;
    int weight;
  };
  std::vector<Seed> seeds;
  for (const auto& [cell, in_cell] : grid) {
    Seed s{Eigen::Vector3d::Zero(), 0};
    for (int i : in_cell) s.at += voxels[size_t(i)].count * voxels[size_t(i)].mean, s.weight += voxels[size_t(i)].count;
    s.at /= double(s.weight);
    seeds.push_back(s);
  }
  std::stable_sort(seeds.begin(), seeds.end(), [](const Seed& a, const Seed& b) { return a.weight > b.weight; });

  const double r2 = radius * radius;
  constexpr int kMaxSteps = 50;
  std::vector<Eigen::Vector3d> modes;
  for (const Seed& seed : seeds) {
    Eigen::Vector3d m = seed.at;
    for (int step = 0; step < kMaxSteps; ++step) {
      const auto [cx, cy, cz] = cell_of(m, radius);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double weight = 0;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find({cx + dx, cy + dy, cz + dz});
            if (it == grid.end()) continue;
            for (int i : it->second)
              if ((voxels[size_t(i)].mean - m).squaredNorm() <= r2)
                sum += voxels[size_t(i)].count * voxels[size_t(i)].mean, weight += voxels[size_t(i)].count;
          }
      if (weight == 0) break;  // an empty window (odd geometry only) ends the walk where it is
      const Eigen::Vector3d next = sum / weight;
      const bool settled = (next - m).norm() < 1e-3 * radius;
      m = next;
      if (settled) break;
    }
    const bool known = std::any_of(modes.begin(), modes.end(), [&](const Eigen::Vector3d& k) {
      return (k - m).squaredNorm() < 0.25 * r2;
    });
    if (!known) modes.push_back(m);
  }
  return modes;
}

}  // namespace vkpose
