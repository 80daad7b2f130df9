// What an Estimator holds (not installed). The public vkpose/io.h functions that need the
// model's objects reach them here.
#pragma once
#include <memory>

#include <vkpose/vkpose.h>

#include "core/worker_pool.h"
#include "engine/device.h"
#include "engine/tuning.h"
#include "models/format/model_weights.h"
#include "src/pipeline/pose_estimator.h"
#include "src/pipeline/pose_search.h"

namespace vkpose {

struct Estimator::Impl {
  Impl(const std::string& model_path, const EstimatorSettings& settings);

  std::shared_ptr<const ModelWeights> weights;
  std::unique_ptr<Context> context;
  std::unique_ptr<PoseEstimator> estimator;
  ModelSummary summary;
  FrameStats last;
  StageTimes last_times;
  bool profile = false;
  std::unique_ptr<PoseSearch> search;
  FramePlan plan;  // the last frame's, reused
  std::vector<HeadOutputs> heads;
  std::string tuning;  // Estimator::tuning_report

  // The device's part of a frame. After a lost device or a frame that did not finish in time the
  // device's state is unknown: that frame and every later one are refused with the first failure.
  void run_network(FramePlan& frame, std::vector<HeadOutputs>& outputs, double* gpu_ms);
  std::string device_failure;  // the first DeviceLost or DeviceTimeout's message; "" while the device works
  VkResult device_failure_result = VK_SUCCESS;
  // The threads of this estimator's CPU work: the stream's steps, the search's windows, the
  // keypoints' votes (last: stopped before what their work uses).
  WorkerPool workers;

  // Throws unless a colour image is given exactly when the model sees colour (image_modality rgb).
  void check_color_given(bool given) const;
  // Estimates on a packed depth of any size (and colour of its size); `convert_ms`: the
  // caller's conversion into it.
  std::vector<Pose> run(const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm,
                        const ColorImage* color, double convert_ms);
};

// The caller's depth view as packed rows; throws on a null pointer, a bad size or stride.
std::vector<uint16_t> packed_depth(const DepthU16& depth);
// Throws unless the colour view has pixel data of a positive size.
void check_color_view(const ColorRgb8& color);
// The caller's colour view (colour models: registered to the depth, of its size) as an image;
// throws on another size. The one check of the colour image's size.
ColorImage color_image(const ColorRgb8& rgb, int width, int height);
// The engine's context options for these settings (the environment's, then the settings').
ContextOptions context_options(const EstimatorSettings& settings);
// Loads the settings' tuning file for the context's device (printing its one warning line when it
// is stale or corrupt) and adds its choices to the context's kernel preferences.
LoadedTuning apply_tuning_file(Context& context, const EstimatorSettings& settings);
// The pose estimator's precision for the public one.
NetworkPrecision network_precision(Precision p);
ModelSummary summary_of(const ModelWeights& weights);
// Internal pose -> public pose; `plan` maps its window back to the caller's pixels.
Pose to_public(const VerifiedPose& p, const FramePlan& plan, int frame_width, int frame_height);
// Public pose -> internal (for the overlay).
ObjectPose to_internal(const Pose& p);

}  // namespace vkpose
