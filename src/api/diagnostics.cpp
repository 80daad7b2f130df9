// vkpose/diagnostics.h over the engine's device records and the pose estimator's intermediates.
#include <vkpose/diagnostics.h>

#include "engine/device.h"
#include "engine/device_profiles.h"
#include "core/error.h"
#include "engine/ops/gemm.h"
#include "engine/pipeline.h"
#include "engine/vector_width.h"
#include "models/format/model_weights.h"
#include "models/format/tensor_file.h"
#include "src/api/estimator_impl.h"
#include "src/pipeline/pose_estimator.h"
#include "src/preprocess/angle_image_file.h"
#include "src/preprocess/point_indices.h"
#include "src/preprocess/point_selection.h"

namespace vkpose {
std::vector<DeviceProfileInfo> list_device_profiles() {
  std::vector<DeviceProfileInfo> out;
  for (const DeviceProfile& p : device_profiles()) out.push_back({p.name, p.device, p.note, p.verified});
  return out;
}

std::vector<std::string> device_summaries() {
  std::vector<std::string> out;
  for (const DeviceCaps& caps : Context::enumerate_devices()) out.push_back(caps.summary());
  return out;
}

std::string selected_device_summary(const EstimatorSettings& settings) {
  Context ctx(context_options(settings));
  const std::string cache = ctx.pipelines().cache_path();
  return "selected " + ctx.caps().summary() + "  gemm tile: " + GemmTiling::for_device(ctx.caps()).str() +
         "\n  pipeline cache: " + (cache.empty() ? "off" : cache) + "\n  Mesa shader cache: " + shader_cache_origin() +
         "\n  validation: " + (ctx.validation_enabled() ? "on" : "off") + "\n";
}

ModelSummary model_summary(const std::string& path) { return summary_of(ModelWeights::load(path)); }

std::string model_file_summary(const std::string& path, bool verify_checksum) {
  const ModelWeights w = ModelWeights::load(path);
  std::string out = w.summary();
  if (verify_checksum) {
    w.verify_data_checksum();
    out += "  data sha256 " + w.data_sha256() + " verified\n";
  }
  return out;
}

int validation_message_count() { return Context::unclaimed_validation_messages(); }

int live_device_count() { return Context::live_contexts(); }

void dump_intermediates(const std::string& model_path, const DepthU16& depth, const Intrinsics& k,
                        const ColorRgb8* color, const DumpSettings& settings, const std::string& out_path) {
  const auto weights = std::make_shared<const ModelWeights>(ModelWeights::load(model_path));
  const ModelConfig& config = weights->config();
  const DepthImage image{depth.width, depth.height, packed_depth(depth)};
  if (depth.width != config.img_w || depth.height != config.img_h)
    throw Error("the depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) + ", the model '" +
                config.name + "' takes " + std::to_string(config.img_w) + "x" + std::to_string(config.img_h) + " depth images");
  ColorImage rgb;  // the pose estimator refuses a missing or unneeded one
  FrameInputs in;
  if (color) {
    rgb = color_image(*color, depth.width, depth.height);
    in.color = &rgb;
  }
  std::vector<int32_t> choose;
  if (!settings.choose_file.empty()) {
    choose = read_choose_file(settings.choose_file, config.n_points, int64_t(depth.width) * depth.height);
    in.choose = &choose;
  }
  PointIndices indices;
  if (!settings.indices_file.empty()) {
    indices = read_point_indices(settings.indices_file, config);
    in.indices = &indices;
  }
  std::vector<float> angles;
  if (!settings.angles_file.empty()) {
    angles = read_angle_image(settings.angles_file, config);
    in.angles = &angles;
  }
  Context ctx(context_options({}));
  EstimatorOptions eo;
  eo.seed = settings.seed;
  eo.keep_intermediates = true;
  eo.replay_indices = in.indices != nullptr;
  eo.replay_angles = in.angles != nullptr;
  eo.precision = network_precision(settings.precision);
  PoseEstimator est(ctx, weights, eo);
  est.estimate(image, {k.fx, k.fy, k.cx, k.cy}, depth.scale_mm, in);
  write_tensor_file(out_path, est.intermediates(), {{"vkpose.dump", "1"}});
}

}  // namespace vkpose
