#include "src/cli/frame_setup.h"

namespace vkpose {

Frame load_frame(const Options& o) {
  Frame f;
  f.weights = std::make_shared<const ModelWeights>(ModelWeights::load(o.required("--model")));
  f.depth = read_depth_png(o.required("--depth"));
  f.camera = parse_camera(o.required("--camera"));
  f.depth_scale_mm = o.number("--depth-scale", f.weights->config().depth_to_m * 1000.0);
  return f;
}

}  // namespace vkpose
