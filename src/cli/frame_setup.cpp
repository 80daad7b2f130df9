#include "src/cli/frame_setup.h"

#include "engine/error.h"

namespace vkpose {

Frame load_frame(const Options& o) {
  Frame f;
  f.weights = std::make_shared<const ModelWeights>(ModelWeights::load(o.required("--model")));
  f.depth = read_depth_png(o.required("--depth"));
  f.camera = parse_camera(o.required("--camera"));
  f.depth_scale_mm = o.number("--depth-scale", f.weights->config().depth_to_m * 1000.0);
  const bool color = f.weights->config().uses_color();
  if (color && !o.has("--color"))
    throw Error(f.weights->path() + ": the model sees the colour image (image_modality rgb): give it with --color C.png");
  if (!color && o.has("--color"))
    throw Error(f.weights->path() + ": the model sees the normal-angle image made from depth; --color is not used by it");
  if (color) f.color = read_color_png(o.get("--color"));
  return f;
}

}  // namespace vkpose
