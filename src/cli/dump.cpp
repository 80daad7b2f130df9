// vkpose dump: one frame with every intermediate written for weights_converter/verification/verify.py;
// --choose, --indices and --angles replay the reference's point selection, point-level indices
// and normal-angle image (the dump's pre.* tensors stay the engine's own results).
#include <optional>

#include <vkpose/diagnostics.h>
#include <vkpose/io.h>

#include "src/cli/commands.h"
#include "src/cli/depth_frames.h"

namespace vkpose {

int cmd_dump(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--seed", "--choose", "--indices", "--angles",
                   "--out", "--precision"});
  o.require_distinct("--out", {"--model", "--depth", "--camera", "--color", "--choose", "--indices", "--angles"});
  const std::string model = o.required("--model"), out = o.required("--out");
  const io::DepthFile depth = io::read_depth_png(o.required("--depth"));
  const io::Camera camera = io::read_camera(o.required("--camera"));
  io::check_camera_size(camera, depth.width, depth.height);
  std::optional<io::ColorFile> color;
  if (o.has("--color")) color = io::read_color_png(o.get("--color"));
  DumpSettings s;
  s.seed = uint32_t(o.integer("--seed", 0, 0, UINT32_MAX));
  s.choose_file = o.get("--choose"), s.indices_file = o.get("--indices"), s.angles_file = o.get("--angles");
  s.precision = parse_precision(o.get("--precision", "fp32"), "--precision");
  const ModelSummary summary = model_summary(model);
  check_color_option(summary, color.has_value());
  const double scale_mm = o.has("--depth-scale") ? o.number("--depth-scale", 0) : summary.depth_unit_mm;
  const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
  dump_intermediates(model, depth.view(scale_mm), camera.intrinsics, color ? &rgb : nullptr, s, out);
  return 0;
}

}  // namespace vkpose
