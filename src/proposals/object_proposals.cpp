#include "src/proposals/object_proposals.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/error.h"
#include "src/proposals/mean_shift.h"
#include "src/proposals/voxel_components.h"

namespace vkpose {
namespace {

// Lengths are in diameters d; the header says what each step does.
constexpr double kMinPlaneSpread = 0.5;     // minor in-plane spread of a support plane
constexpr double kVoxel = 1.0 / 8;          // voxel edge ...
constexpr double kVoxelSpacings = 1.5;      // ... and at least this many sample spacings
constexpr double kSplitExtent = 1.5;        // components wider than this are split
constexpr double kKernelRadius = 0.5;       // mean-shift flat kernel
constexpr double kMaxFill = 1.0;            // parts with a larger q are split again ...
constexpr double kFineKernelRadius = 0.35;  // ... with this kernel
constexpr double kAssignRadius = 0.75;      // a voxel joins its nearest mode within this
constexpr double kCentrePush = 0.25;        // visible-surface mean -> centre, along the ray
constexpr double kSuppressRadius = 0.5;     // non-maximum suppression
constexpr double kPeakFill = 0.5;           // q above which the score falls
constexpr double kCutWeight = 1.0;          // the score is divided by 1 + kCutWeight * cut
constexpr double kMinFill = 0.03;           // clusters with a smaller q are dropped ...
constexpr int kMinSupport = 8;              // ... and those with fewer points

void validate(const MetricDepth& depth, const ProposalOptions& o) {
  if (!(o.diameter_m > 0) || !std::isfinite(o.diameter_m))
    throw Error("propose_objects: diameter_m must be a positive number of metres, got " + std::to_string(o.diameter_m));
  if (o.pixel_stride < 1) throw Error("propose_objects: pixel_stride must be >= 1, got " + std::to_string(o.pixel_stride));
  if (o.max_proposals < 0 || o.max_planes < 0)
    throw Error("propose_objects: max_proposals and max_planes must be >= 0");
  if (depth.width < 0 || depth.height < 0 || int64_t(depth.z.size()) != int64_t(depth.width) * depth.height)
    throw Error("propose_objects: the depth holds " + std::to_string(depth.z.size()) + " values for " +
                std::to_string(depth.width) + "x" + std::to_string(depth.height) + " pixels");
  const CameraIntrinsics& c = depth.camera;
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) ||
      !std::isfinite(c.cy))
    throw Error("propose_objects: the camera needs finite intrinsics with fx, fy > 0");
}

std::vector<Eigen::Vector3f> sampled_points(const MetricDepth& depth, int stride) {
  std::vector<Eigen::Vector3f> points;
  for (int v = 0; v < depth.height; v += stride)
    for (int u = 0; u < depth.width; u += stride) {
      const float z = depth.at(u, v);
      if (z > 0 && std::isfinite(z)) points.push_back(depth.point(u, v, z));
    }
  return points;
}

// Removes the support planes from `points` (see the header, step 2) and returns them.
std::vector<SupportPlane> remove_support_planes(std::vector<Eigen::Vector3f>& points, const ProposalOptions& o,
                                                PlaneFitOptions fit) {
  std::vector<SupportPlane> planes;
  const double all = double(points.size()), share_of_all = fit.min_inlier_share;
  for (int k = 0; k < o.max_planes; ++k) {
    if (points.empty()) break;
    fit.seed = o.seed + uint32_t(k);
    // Every plane must hold that share of all the points, not just of those the previous left.
    fit.min_inlier_share = share_of_all * all / double(points.size());
    const std::optional<SupportPlane> plane = fit_support_plane(points, fit);
    if (!plane || plane->minor_spread_m < kMinPlaneSpread * o.diameter_m) break;
    planes.push_back(*plane);
    std::erase_if(points, [&](const Eigen::Vector3f& p) { return is_plane_inlier(*plane, p, fit); });
  }
  // Outside every band already, so the camera side is distance > 0.
  std::erase_if(points, [&](const Eigen::Vector3f& p) {
    return std::any_of(planes.begin(), planes.end(),
                       [&](const SupportPlane& s) { return s.distance(p.cast<double>()) < 0; });
  });
  return planes;
}

double voxel_edge(std::vector<Eigen::Vector3f> points, const MetricDepth& depth, const ProposalOptions& o) {
  double far_z = 0;
  if (!points.empty()) {
    const auto at = points.begin() + std::ptrdiff_t(points.size() * 9 / 10);
    std::nth_element(points.begin(), at, points.end(),
                     [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a.z() < b.z(); });
    far_z = at->z();
  }
  const double spacing = o.pixel_stride * far_z / std::min(depth.camera.fx, depth.camera.fy);
  return std::max(kVoxel * o.diameter_m, kVoxelSpacings * spacing);
}

struct Cluster {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int support = 0;
  // Voxel links from it to the rest of its component per voxel of it: 0 for a component kept
  // whole; small where touching objects were cut apart (they meet at a contact), large for a
  // patch cut out of a larger smooth surface.
  double cut = 0;
};

Cluster cluster_of(const std::vector<Voxel>& voxels, const std::vector<int>& members) {
  Cluster c;
  for (int i : members) c.mean += voxels[size_t(i)].count * voxels[size_t(i)].mean, c.support += voxels[size_t(i)].count;
  if (c.support > 0) c.mean /= double(c.support);
  return c;
}

double largest_distance(const std::vector<Voxel>& voxels, const std::vector<int>& members, const Eigen::Vector3d& from) {
  double d2 = 0;
  for (int i : members) d2 = std::max(d2, (voxels[size_t(i)].mean - from).squaredNorm());
  return std::sqrt(d2);
}

// `members` cut at the mean-shift modes of kernel `radius`: each voxel goes to its nearest mode
// if that is within kAssignRadius diameters.
std::vector<std::vector<int>> mean_shift_parts(const std::vector<Voxel>& voxels, const std::vector<int>& members,
                                               double radius, double d) {
  const std::vector<Eigen::Vector3d> modes = mean_shift_modes(voxels, members, radius);
  std::vector<std::vector<int>> parts(modes.size());
  for (int i : members) {
    size_t best = 0;
    double best_d2 = INFINITY;
    for (size_t m = 0; m < modes.size(); ++m) {
      const double d2 = (voxels[size_t(i)].mean - modes[m]).squaredNorm();
      if (d2 < best_d2) best = m, best_d2 = d2;
    }
    if (best_d2 <= kAssignRadius * kAssignRadius * d * d) parts[best].push_back(i);
  }
  std::erase_if(parts, [](const std::vector<int>& p) { return p.empty(); });
  return parts;
}

// The object-sized clusters of the points (header, step 3). `fill` is a cluster's q.
template <typename Fill>
std::vector<Cluster> object_clusters(const std::vector<Eigen::Vector3f>& points, double voxel_m, double d,
                                     const Fill& fill) {
  const VoxelComponents vc = voxel_components(points, voxel_m);
  std::vector<Cluster> clusters;
  std::vector<int> part_of(vc.voxels.size(), -1);
  for (const std::vector<int>& members : vc.members) {
    const Cluster whole = cluster_of(vc.voxels, members);
    if (2 * largest_distance(vc.voxels, members, whole.mean) <= kSplitExtent * d) {
      clusters.push_back(whole);
      continue;
    }
    std::vector<std::vector<int>> parts;
    for (std::vector<int>& part : mean_shift_parts(vc.voxels, members, kKernelRadius * d, d)) {
      // More points than a disk of the diameter: objects the wide kernel merged.
      if (fill(cluster_of(vc.voxels, part)) > kMaxFill)
        for (std::vector<int>& finer : mean_shift_parts(vc.voxels, part, kFineKernelRadius * d, d))
          parts.push_back(std::move(finer));
      else
        parts.push_back(std::move(part));
    }
    for (size_t m = 0; m < parts.size(); ++m)
      for (int i : parts[m]) part_of[size_t(i)] = int(m);
    for (size_t m = 0; m < parts.size(); ++m) {
      Cluster c = cluster_of(vc.voxels, parts[m]);
      int links = 0;
      for (int i : parts[m])
        for (int k = vc.neighbour_start[size_t(i)]; k < vc.neighbour_start[size_t(i) + 1]; ++k)
          links += part_of[size_t(vc.neighbours[size_t(k)])] != int(m);
      c.cut = double(links) / double(parts[m].size());
      clusters.push_back(c);
    }
    for (int i : members) part_of[size_t(i)] = -1;
  }
  return clusters;
}

}  // namespace

Proposals propose_objects(const MetricDepth& depth, const ProposalOptions& o) {
  validate(depth, o);
  const double d = o.diameter_m;
  Proposals out;
  std::vector<Eigen::Vector3f> points = sampled_points(depth, o.pixel_stride);
  out.planes = remove_support_planes(points, o, PlaneFitOptions{});

  // q of a cluster (header, step 5).
  const double f = std::sqrt(depth.camera.fx * depth.camera.fy);
  const auto centre_of = [&](const Cluster& c) { return Eigen::Vector3d(c.mean + kCentrePush * d * c.mean.normalized()); };
  const auto fill = [&](const Cluster& c) {
    const double disk_px = f * d / centre_of(c).z();
    return c.support / (std::numbers::pi / 4 * disk_px * disk_px / double(o.pixel_stride * o.pixel_stride));
  };
  std::vector<ObjectProposal> candidates;
  for (const Cluster& c : object_clusters(points, voxel_edge(points, depth, o), d, fill)) {
    const double q = fill(c);
    if (c.support < kMinSupport || q < kMinFill) continue;
    ObjectProposal p;
    p.centre = centre_of(c);
    p.pixel = depth.project(p.centre);
    p.support = c.support;
    p.score = (q <= kPeakFill ? q : kPeakFill * kPeakFill / q) / (1 + kCutWeight * c.cut);
    candidates.push_back(p);
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const ObjectProposal& a, const ObjectProposal& b) { return a.score > b.score; });
  for (const ObjectProposal& p : candidates) {
    if (int(out.objects.size()) >= o.max_proposals) break;
    const bool suppressed = std::any_of(out.objects.begin(), out.objects.end(), [&](const ObjectProposal& k) {
      return (k.centre - p.centre).norm() < kSuppressRadius * d;
    });
    if (!suppressed) out.objects.push_back(p);
  }
  return out;
}

}  // namespace vkpose
