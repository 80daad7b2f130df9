// What an Estimator holds (not installed). The public vkpose/io.h functions that need the
// model's objects reach them here.
#pragma once
#include <memory>

#include <vkpose/vkpose.h>

#include "engine/device.h"
#include "models/format/model_weights.h"
#include "src/pipeline/pose_estimator.h"
#include "src/preprocess/camera_mapping.h"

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
  MappingOptions mapping;
  ColorImage color;

  // A packed depth image of any size -> the model's input size; `camera` is adjusted to it. The
  // colour image of a colour model (`rgb`, the depth's size) goes the same way into `color`.
  DepthImage model_input(std::vector<uint16_t> packed, int width, int height, CameraIntrinsics& camera,
                         const ColorRgb8* rgb, ColorImage* color) const;
  // Estimates on a model-sized depth (and colour); `convert_ms`: the caller's conversion into it.
  std::vector<Pose> run(const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm,
                        const ColorImage* color, double convert_ms);
};

// The caller's depth view as packed rows; throws on a null pointer, a bad size or stride.
std::vector<uint16_t> packed_depth(const DepthU16& depth);
// Throws unless the colour view has pixel data of a positive size.
void check_color_view(const ColorRgb8& color);
// The engine's context options for these settings (the environment's, then the settings').
ContextOptions context_options(const EstimatorSettings& settings);
// The pose estimator's precision for the public one.
NetworkPrecision network_precision(Precision p);
ModelSummary summary_of(const ModelWeights& weights);
// Internal pose -> public pose.
Pose to_public(const ObjectPose& p);
// Public pose -> internal (for the overlay).
ObjectPose to_internal(const Pose& p);

}  // namespace vkpose
