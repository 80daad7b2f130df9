#include "src/pipeline/input_plan.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace vkpose {
namespace {

// The focal length the network would see, against the trained one.
void check_focal(const ModelConfig& model, double fx_seen, double fy_seen, const char* how) {
  if (!model.input_camera) return;
  const InputCamera& k = *model.input_camera;
  const double rx = fx_seen / k.fx, ry = fy_seen / k.fy;
  const double worst = std::max({rx, 1 / rx, ry, 1 / ry});
  if (worst <= kMaxFocalFactor) return;
  std::ostringstream s;
  s.precision(5);
  s << how << " shows the model '" << model.name << "' a focal length of fx " << fx_seen << ", fy " << fy_seen
    << " px; it was trained at fx " << k.fx << ", fy " << k.fy << " px (a factor " << worst << ", more than "
    << kMaxFocalFactor << ")";
  throw Error(s.str());
}

}  // namespace

InputPlan plan_input(const ModelConfig& model, int width, int height, const CameraIntrinsics& camera, FrameFit fit,
                     int crop_x, int crop_y) {
  InputPlan plan;
  const bool window_model = model.input_camera && model.input_camera->window;
  if (fit == FrameFit::Crop || (fit == FrameFit::Auto && !window_model)) {
    plan.mapping.mode = fit == FrameFit::Crop ? MappingMode::Crop : MappingMode::Resize;
    plan.mapping.crop_x = crop_x, plan.mapping.crop_y = crop_y;
  }
  if (fit == FrameFit::Resize || (fit == FrameFit::Auto && !window_model)) {
    const CameraMapping m = plan_camera_mapping(width, height, model.img_w, model.img_h, plan.mapping);
    const CameraIntrinsics k = map_intrinsics(m, camera);
    check_focal(model, k.fx, k.fy, "resizing the frame to the model's input");
    return plan;
  }
  if (fit == FrameFit::Crop) {
    check_focal(model, camera.fx, camera.fy, "a crop window of the frame");
    return plan;
  }
  // A window model: to the trained focal length (within 1 %, the frame is used as it is).
  const InputCamera& k = *model.input_camera;
  int w = width, h = height;
  if (std::abs(camera.fx / k.fx - 1) > 0.01 || std::abs(camera.fy / k.fy - 1) > 0.01) {
    const double sx = k.fx / camera.fx, sy = k.fy / camera.fy;
    if (sx > kMaxUpscale || sy > kMaxUpscale) {
      std::ostringstream s;
      s.precision(5);
      s << "the camera's focal length (fx " << camera.fx << ", fy " << camera.fy << " px) is too short for the model '"
        << model.name << "', trained at fx " << k.fx << ", fy " << k.fy << " px: matching it needs an upscale by "
        << std::max(sx, sy) << ", at most " << kMaxUpscale << " is allowed";
      throw Error(s.str());
    }
    w = std::max(1, int(std::lround(width * sx))), h = std::max(1, int(std::lround(height * sy)));
    plan.rescale = true;
    plan.to_focal = plan_rescale(width, height, w, h);
  }
  if (w < model.img_w || h < model.img_h) {
    std::ostringstream s;
    s << "the frame is " << width << "x" << height;
    if (plan.rescale) s << " (" << w << "x" << h << " at the trained focal length)";
    s << ", smaller than the model's " << model.img_w << "x" << model.img_h << " window";
    throw Error(s.str());
  }
  plan.search = w > model.img_w || h > model.img_h;
  plan.mapping.mode = MappingMode::Crop;  // the frame is exactly one window when not searching
  return plan;
}

}  // namespace vkpose
