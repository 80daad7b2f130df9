#include "src/scene/metric_depth.h"

#include "core/error.h"

namespace vkpose {

void to_metric_depth(const std::vector<uint16_t>& depth, int width, int height, double metres_per_unit,
                     const CameraIntrinsics& camera, MetricDepth& m) {
  if (int64_t(depth.size()) != int64_t(width) * height) throw Error("metric_depth: the depth image has the wrong size");
  m.width = width, m.height = height, m.camera = camera;
  m.z.resize(depth.size());
  for (size_t i = 0; i < depth.size(); ++i) m.z[i] = float(depth[i] * metres_per_unit);
}

}  // namespace vkpose
