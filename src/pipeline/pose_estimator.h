// One depth frame to one pose per object: the CPU steps (hole filling, point selection), the
// recorded SwinDePose graph on the GPU, then voting and the keypoint fit on the CPU. The graph
// is compiled once for the frame size; every frame only writes its inputs and replays it.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/graph.h"
#include "src/io/camera.h"
#include "src/io/color_image.h"
#include "src/io/depth_image.h"
#include "models/format/model_weights.h"
#include "src/pose/pose_recovery.h"
#include "src/preprocess/point_indices.h"
#include "models/format/tensor_file.h"
#include "src/pipeline/build_policy.h"

namespace vkpose {

struct EstimatorOptions {
  uint32_t seed = 0;        // point selection
  bool profile = false;     // per-dispatch GPU timestamps
  bool keep_intermediates = false;  // every stage readable afterwards (vkpose dump, verify.py)
  bool replay_indices = false;  // RandLA-Net uses FrameInputs::indices instead of the engine's KNN
  NetworkPrecision precision = NetworkPrecision::Auto;
};

// What a frame may bring besides the depth image.
struct FrameInputs {
  const std::vector<int32_t>* choose = nullptr;  // replaces the seeded point selection (parity runs)
  const ColorImage* color = nullptr;             // required by models whose image_modality is rgb
  const PointIndices* indices = nullptr;         // required with EstimatorOptions::replay_indices
};

// Milliseconds per stage of the last frame. GPU stages come from timestamps (when profiling).
struct StageTimes {
  double fill_and_select = 0;  // CPU
  double upload_run_readback = 0;  // wall clock around the GPU submission
  double preprocess = 0, image_branch = 0, point_branch = 0, heads = 0;  // GPU
  double voting = 0, fit = 0;  // CPU
  double refine_verify = 0;    // CPU: hypotheses, ICP, verification
  int windows = 1;             // network runs (the GPU stages are their sums)
  double total = 0;
  std::string table() const;
};

struct FrameResult {
  std::vector<ObjectPose> poses;
  int valid_pixels = 0;
  StageTimes times;
};

// The CPU steps' result for one frame, ready for the network (owns its buffers, so that the
// next frame can be prepared while the GPU runs this one; prepare() reuses them).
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

// How the model's configuration sets up voting (bandwidth, iterations, one pose per object or
// per detected class).
PoseOptions recovery_options(const ModelConfig& config);

class PoseEstimator {
 public:
  PoseEstimator(Context& context, std::shared_ptr<const ModelWeights> weights, int height, int width,
                EstimatorOptions options = {});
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
  // (weights_converter/README.md); needs keep_intermediates.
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
