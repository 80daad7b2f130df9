// One depth frame to one pose per object: the CPU steps before the network (frame_steps.h), the
// recorded SwinDePose graph on the GPU, then voting and the keypoint fit on the CPU. The graph is
// compiled once for the model's input size; every frame only writes its inputs and replays it.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/graph.h"
#include "models/format/model_weights.h"
#include "models/format/tensor_file.h"
#include "src/io/camera.h"
#include "src/io/color_image.h"
#include "src/io/depth_image.h"
#include "src/pipeline/build_policy.h"
#include "src/pipeline/frame_steps.h"
#include "src/pipeline/stage_times.h"
#include "src/pose/pose_recovery.h"
#include "src/preprocess/point_indices.h"

namespace vkpose {

struct EstimatorOptions {
  uint32_t seed = 0;        // point selection
  bool profile = false;     // per-dispatch GPU timestamps
  bool keep_intermediates = false;  // every stage readable afterwards (vkpose dump, verify.py)
  bool replay_indices = false;  // RandLA-Net uses FrameInputs::indices instead of the engine's KNN
  bool replay_angles = false;   // the network uses FrameInputs::angles instead of the engine's angle image
  NetworkPrecision precision = NetworkPrecision::Auto;
};

// What a frame may bring besides the depth image.
struct FrameInputs {
  const std::vector<int32_t>* choose = nullptr;  // replaces the seeded point selection (parity runs)
  const ColorImage* color = nullptr;             // required by models whose image_modality is rgb, of the depth's size
  const PointIndices* indices = nullptr;         // required with EstimatorOptions::replay_indices
  const std::vector<float>* angles = nullptr;    // required with EstimatorOptions::replay_angles: f32 [H, W, 3] codes
};

struct FrameResult {
  std::vector<ObjectPose> poses;
  int valid_pixels = 0;
  StageTimes times;
};

class PoseEstimator {
 public:
  // For the model's input size (ModelConfig::img_w x img_h).
  PoseEstimator(Context& context, std::shared_ptr<const ModelWeights> weights, EstimatorOptions options = {});
  ~PoseEstimator();

  // `depth_scale_mm`: millimetres per unit of `depth`. Throws a clear Error on a depth image of
  // the wrong size, too few valid pixels, bad intrinsics, or a missing or mismatched input.
  FrameResult estimate(const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm = 1.0,
                       const FrameInputs& inputs = {});

  // estimate() in three steps that may run on different threads for different frames (one
  // call of each at a time): prepare() and recover() touch no state of the estimator, and
  // run_network() is the only step that uses the GPU. `choose` replaces the seeded selection.
  // Fills `frame`, reusing its buffers.
  void prepare(const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm,
               const std::vector<int32_t>* choose, PreparedFrame& frame) const;
  HeadOutputs run_network(const PreparedFrame& frame, const FrameInputs& inputs = {});
  std::vector<ObjectPose> recover(const HeadOutputs& heads, PoseTimings* timings = nullptr) const;

  // Every stage of the last frame under the reference's golden names and PyTorch layouts
  // (models/swindepose_dump.h, weights_converter/README.md); needs keep_intermediates.
  std::vector<TensorBlob> intermediates() const;
  Profile profile() const;
  // Adds the last run's GPU stage times (profiling: per-dispatch timestamps) to `times`.
  void add_gpu_stage_times(StageTimes& times) const;
  uint32_t seed() const;
  const ModelWeights& weights() const { return *weights_; }
  const MemoryPlanStats& memory() const;
  // Whether UPerHead's 3x3 convolutions run as Winograd (dropped when the memory budget is tight).
  bool uses_winograd() const;
  NetworkPrecision precision() const;  // F32 or F16: what Auto chose

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::shared_ptr<const ModelWeights> weights_;
};

}  // namespace vkpose
