#include "src/pipeline/frame_steps.h"

#include <cmath>
#include <sstream>

#include "engine/error.h"
#include "models/preprocess/preprocess_graph.h"
#include "core/clock.h"
#include "src/preprocess/back_projection.h"
#include "src/preprocess/depth_fill.h"
#include "src/preprocess/point_selection.h"

namespace vkpose {
namespace {

// The filled depth in the model's own unit (LineMod: mm); only a depth in another unit is copied
// (into `rescaled`, reused).
std::vector<float> filled_depth(const DepthImage& depth, double depth_scale_mm, const ModelConfig& c,
                                std::vector<uint16_t>& rescaled) {
  if (!(depth_scale_mm > 0) || !std::isfinite(depth_scale_mm)) throw Error("the depth scale must be a positive number");
  check_depth_range(depth, depth_scale_mm, c);
  const double factor = depth_scale_mm / (c.depth_to_m * 1000.0);
  if (std::abs(factor - 1.0) <= 1e-12) return fill_depth(depth.data, depth.height, depth.width, c);
  rescaled.resize(depth.data.size());
  for (size_t i = 0; i < depth.data.size(); ++i)
    rescaled[i] = uint16_t(std::min(65535.0, std::round(depth.data[i] * factor)));
  return fill_depth(rescaled, depth.height, depth.width, c);
}

}  // namespace

// Before the hole filling, which would grow a few measurements into many: at least
// min_valid_points raw pixels must hold a depth in (0, fill_max_depth]. (The official loader
// counts the filled depth: Dataset.get_item's len(choose) < 400 in the official swin_de_pose/datasets/linemod/linemod_dataset.py; select_points repeats that check after filling.)
void check_depth_range(const DepthImage& depth, double depth_scale_mm, const ModelConfig& c) {
  const double max_units = c.fill_max_depth * 1000.0 / depth_scale_mm;
  int64_t measured = 0, in_range = 0;
  for (uint16_t d : depth.data) measured += d > 0, in_range += d > 0 && d <= max_units;
  if (in_range >= c.min_valid_points) return;
  std::ostringstream s;
  s << "the depth image has " << (in_range ? "only " + std::to_string(in_range) : std::string("no"))
    << " valid depth pixels in (0, " << c.fill_max_depth << " m] (" << measured << " non-zero at "
    << depth_scale_mm << " mm per unit); the model needs at least " << c.min_valid_points;
  throw Error(s.str());
}

void prepare_frame(const ModelConfig& c, uint32_t seed, const DepthImage& depth, const CameraIntrinsics& cam,
                   double depth_scale_mm, const std::vector<int32_t>* choose, PreparedFrame& f) {
  const auto start = Clock::now();
  const int width = c.img_w, height = c.img_h;
  if (depth.width != width || depth.height != height)
    throw Error("depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                ", the estimator was built for " + std::to_string(width) + "x" + std::to_string(height));
  if (int64_t(depth.data.size()) != int64_t(depth.width) * depth.height) throw Error("depth image data has the wrong size");
  validate_intrinsics(cam, "camera");
  f.camera = cam;
  f.filled = filled_depth(depth, depth_scale_mm, c, f.rescaled);
  f.valid_pixels = 0;
  for (float d : f.filled) f.valid_pixels += d > 0;
  if (f.valid_pixels == 0) throw Error("the depth image has no valid depth (all pixels are 0 after hole filling)");
  if (choose) {  // a replayed point selection (parity runs) instead of the seeded one
    if (int64_t(choose->size()) != c.n_points)
      throw Error("the point selection has " + std::to_string(choose->size()) + " indices, the model samples " +
                  std::to_string(c.n_points) + " points");
    for (int32_t p : *choose)
      if (p < 0 || int64_t(p) >= int64_t(width) * height)
        throw Error("the point selection holds pixel index " + std::to_string(p) + ", outside the " +
                    std::to_string(width) + "x" + std::to_string(height) + " image");
    f.choose.assign(choose->begin(), choose->end());
  } else {
    f.choose = select_points(f.filled, c.n_points, seed, c.min_valid_points);
  }
  back_project(f.filled, width, {cam.fx, cam.fy, cam.cx, cam.cy}, raw_units_per_metre(c), f.choose, f.xyz);
  f.ms = ms_since(start);
}

std::vector<ObjectPose> recover_frame(const ModelWeights& weights, const HeadOutputs& h, PoseTimings* timings) {
  PoseOptions po = recovery_options(weights.config());
  po.timings = timings;
  return recover_poses(h, weights.objects(), po);
}

}  // namespace vkpose
