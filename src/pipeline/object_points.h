// The measured points that may belong to an object whose centre is estimated at `centre`: the
// frame's depth pixels within `radius` of it in 3-D, those on a supporting plane removed (they
// would pull the fit onto the floor), thinned to at most `max_points` by a regular pixel stride.
#pragma once
#include <vector>

#include <Eigen/Core>

#include "src/proposals/support_plane.h"
#include "src/scene/metric_depth.h"

namespace vkpose {

struct ObjectPointsOptions {
  double radius_m = 0.07;
  double plane_margin_m = 0.004;  // points closer than this to a supporting plane are the plane's
  int max_points = 300;
};

std::vector<Eigen::Vector3f> object_points(const MetricDepth& scene, const std::vector<SupportPlane>& planes,
                                           const Eigen::Vector3d& centre, const ObjectPointsOptions& options);

}  // namespace vkpose
