// Where an object of known diameter may be in a whole depth frame, from depth alone: the
// support planes are removed by RANSAC, what stands on their camera side is clustered at the
// object's scale, and each plausible cluster becomes a candidate object centre, best first. A
// window network is then pointed at the candidates' pixels.
//
// Method (constants in object_proposals.cpp, d = diameter_m):
//  1. Back-project every pixel_stride-th pixel of each pixel_stride-th row with a depth.
//  2. Up to max_planes support planes (fit_support_plane, seed + plane number), each on the
//     points the previous ones left but holding min_inlier_share (0.2) of all the sampled
//     points (so a plane through several objects is not taken for a second table); a plane is
//     kept only when it is wide (minor in-plane spread >= d / 2, so a large flat face of an
//     object is not taken for a table). Plane inliers are removed; of the rest only points on
//     the camera side of every kept plane stay.
//  3. Voxels of max(d / 8, 1.5 sample spacings at the 90th-percentile depth), 26-connected
//     components. A component wider than 1.5 d (twice its largest distance from its mean) holds
//     touching objects: it is cut at the modes of a mean shift with a flat kernel of radius d / 2,
//     each voxel going to its nearest mode if that is within 0.75 d; a part with q > 1 (below)
//     holds more than one object's worth and is cut again with a kernel of 0.35 d.
//  4. Each cluster's centre is its points' mean pushed d / 4 further along the viewing ray: the
//     visible surface is the near side of the object, and the mean depth of a uniformly sampled
//     hemisphere of radius d / 2 lies d / 4 in front of the sphere's centre.
//  5. q = support / (expected support of a disk of diameter d at the centre's depth,
//     (pi / 4) (f d / z)^2 / pixel_stride^2, f = sqrt(fx fy)). A whole object fills part of that
//     disk, a 20 %-visible one less, several merged objects or a patch of a larger surface
//     more. cut = voxel links from a part of a cut component to the rest of it, per voxel of
//     the part (0 for a component kept whole): small where touching objects meet at a contact,
//     large for a patch cut out of a larger smooth surface.
//     score = (q <= 0.5 ? q : 0.5^2 / q) / (1 + cut).
//     Clusters with q < 0.03 or fewer than 8 points are dropped, and a proposal within d / 2 of
//     a better one is suppressed.
#pragma once
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "src/proposals/support_plane.h"
#include "src/scene/metric_depth.h"

namespace vkpose {

struct ObjectProposal {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // camera frame, metres: the estimated object centre
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();   // projection of centre (column, row), not rounded
  int support = 0;                                   // sampled measured points assigned to it
  double score = 0;                                  // higher is more object-like (see above)
};

struct ProposalOptions {
  double diameter_m = 0;  // the object's diameter (models_info "diameter"), metres
  int max_proposals = 4;
  int pixel_stride = 2;   // sample every pixel_stride-th pixel of every pixel_stride-th row
  int max_planes = 2;
  uint32_t seed = 0;
};

struct Proposals {
  std::vector<SupportPlane> planes;     // in the order found
  std::vector<ObjectProposal> objects;  // best first, at most max_proposals
};

// Throws an Error for diameter_m <= 0, pixel_stride < 1, max_proposals or max_planes < 0,
// non-positive focal lengths or a z of the wrong size; any valid frame, empty included, gives
// a result (possibly no planes and no objects).
Proposals propose_objects(const MetricDepth& depth, const ProposalOptions& o);

}  // namespace vkpose
