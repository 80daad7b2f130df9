// How a frame reaches the network, decided from the geometry the model was trained on
// (ModelConfig::input_camera) and the caller's choice:
//   - a window model (trained on windows of a larger camera frame) meeting a larger frame: the
//     frame is first rescaled to the focal length the model was trained at (nearest neighbour;
//     poses stay in the caller's camera frame, only the intrinsics change), then object proposals
//     choose the windows (`search`);
//   - a whole-frame model, or a model file without input_camera (the default: whole-frame, no
//     focal check): today's resize-and-centre-crop to the input;
//   - a forced fit (resize, or crop at a given window): that one mapping.
// A mapping that would show the network a focal length more than kMaxFocalFactor away from the
// one it was trained at is refused, naming both; so is a rescale beyond kMaxUpscale.
#pragma once
#include "core/model_config.h"
#include "src/io/camera.h"
#include "src/preprocess/camera_mapping.h"

namespace vkpose {

enum class FrameFit { Auto, Resize, Crop };
inline constexpr double kMaxFocalFactor = 1.25;

struct InputPlan {
  bool rescale = false;        // the frame is first brought to the trained focal length (`to_focal`)
  CameraMapping to_focal;
  bool search = false;         // proposals choose the windows (a window model on a larger frame)
  MappingOptions mapping;      // otherwise: the one mapping onto the input
};

InputPlan plan_input(const ModelConfig& model, int width, int height, const CameraIntrinsics& camera, FrameFit fit,
                     int crop_x = -1, int crop_y = -1);

}  // namespace vkpose
