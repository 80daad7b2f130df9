// A frame's CPU steps around the network: prepare (hole filling, point selection, back
// projection) before it, recover (voting and the keypoint fit) after it. Neither touches the
// GPU, so the next frame can be prepared while the network runs this one.
#pragma once
#include <cstdint>
#include <vector>

#include "models/format/model_weights.h"
#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "src/pose/pose_recovery.h"

namespace vkpose {

// The CPU steps' result for one frame, ready for the network (owns its buffers; prepare_frame()
// reuses them).
struct PreparedFrame {
  std::vector<float> filled;    // [H, W] filled depth, the model's unit
  std::vector<int32_t> choose;  // [N] pixel indices
  std::vector<float> xyz;       // [N, 3] metres
  std::vector<uint16_t> rescaled;  // scratch: the raw depth in the model's unit, when it differs
  CameraIntrinsics camera;
  int valid_pixels = 0;
  double ms = 0;
};

// At least min_valid_points raw pixels with a depth in (0, fill_max_depth], else an Error naming
// the counts: a frame (or window) with less cannot be estimated.
void check_depth_range(const DepthImage& depth, double depth_scale_mm, const ModelConfig& config);

// Fills `frame` from a depth image of the model's input size (`depth_scale_mm`: millimetres per
// unit of `depth`); `choose` replaces the point selection seeded by `seed` (parity runs). Throws a
// clear Error on a depth image of another size, too few valid pixels, bad intrinsics or a bad
// point selection.
void prepare_frame(const ModelConfig& config, uint32_t seed, const DepthImage& depth, const CameraIntrinsics& camera,
                   double depth_scale_mm, const std::vector<int32_t>* choose, PreparedFrame& frame);

// One pose per object (or detected class) from the network's outputs.
std::vector<ObjectPose> recover_frame(const ModelWeights& weights, const HeadOutputs& heads, PoseTimings* timings = nullptr);

}  // namespace vkpose
