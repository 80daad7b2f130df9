// vkpose estimate: depth frames to poses, over the public API only (vkpose/vkpose.h, io.h).
// One frame: pretty JSON on stdout, optional overlay and timings. Several frames (--depth given
// more than once, or a directory): one JSON line per frame, the model loaded once; colour models
// take as many --color images, paired with the depth frames in order.
#include <cstdio>
#include <optional>
#include <stdexcept>

#include <vkpose/io.h>
#include <vkpose/vkpose.h>

#include "src/cli/commands.h"
#include "src/cli/depth_frames.h"

namespace vkpose {

int cmd_estimate(const std::vector<std::string>& args) {
  Options o(args,
            {"--model", "--depth", "--camera", "--depth-scale", "--color", "--seed", "--overlay", "--mesh", "--gt",
             "--device", "--precision", "--fit", "--crop", "--refine", "--windows", "--hypotheses", "--tuning"},
            {"--timings", "--no-tuning"}, {"--depth", "--color"});
  o.require_distinct("--overlay", {"--model", "--depth", "--camera", "--color", "--mesh", "--gt"});
  const std::vector<std::string> files = image_files(o, "--depth"), colors = image_files(o, "--color");
  if (files.empty()) throw std::runtime_error("missing required option --depth");
  if (!colors.empty() && colors.size() != files.size())
    throw std::runtime_error(std::to_string(files.size()) + " depth frame(s) but " + std::to_string(colors.size()) +
                             " --color image(s): give one colour image per depth frame, in the same order");
  const bool stream = files.size() > 1;
  if (stream)
    for (const char* single : {"--overlay", "--timings"})
      if (o.has(single) || o.flag(single)) throw std::runtime_error(std::string(single) + " takes one depth frame, not " + std::to_string(files.size()));
  const io::Camera camera = io::read_camera(o.required("--camera"));
  io::DepthFile depth = io::read_depth_png(files[0]);
  io::check_camera_size(camera, depth.width, depth.height);
  std::optional<io::ColorFile> color;
  if (!colors.empty()) color = io::read_color_png(colors[0]);
  const double given_scale_mm = o.number("--depth-scale", 0);  // before the device starts: errors first
  Estimator est(o.required("--model"), estimator_settings(o, o.flag("--timings")));
  check_color_option(est.model(), color.has_value());
  const double scale_mm = o.has("--depth-scale") ? given_scale_mm : est.model().depth_unit_mm;

  if (!stream) {
    const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
    const ColorRgb8* rgb_ptr = color ? &rgb : nullptr;
    std::vector<Pose> poses = est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);
    const double first_frame_ms = est.last_frame().total_ms;
    if (o.flag("--timings")) poses = est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);  // shaders compiled
    if (o.has("--overlay"))
      io::write_overlay(o.get("--overlay"), est, depth, camera.intrinsics, poses, o.get("--mesh"), o.get("--gt"));
    std::fputs(io::poses_json(poses, est.model().path, est.last_frame().valid_pixels).c_str(), stdout);
    if (o.flag("--timings"))
      std::fprintf(stderr, "\nsecond frame (the first, with shader compilation, took %.0f ms):\n%s", first_frame_ms,
                   est.timings_report().c_str());
    return 0;
  }
  // The first frame is read again by the stream: a stream frame owns its images.
  ProgressBar bar(files.size());
  est.estimate_stream(
      files.size(),
      [&](size_t i) {
        io::DepthFile d = io::read_depth_png(files[i]);
        io::check_camera_size(camera, d.width, d.height);
        StreamFrame f{std::move(d.data), d.width, d.height, scale_mm, camera.intrinsics, {}};
        if (!colors.empty()) {
          io::ColorFile c = io::read_color_png(colors[i]);
          if (c.width != f.width || c.height != f.height)
            throw std::runtime_error(colors[i] + ": the colour image is " + std::to_string(c.width) + "x" +
                                     std::to_string(c.height) + ", its depth frame " + files[i] + " " +
                                     std::to_string(f.width) + "x" + std::to_string(f.height));
          f.rgb = std::move(c.rgb);
        }
        return f;
      },
      [&](size_t i, const std::vector<Pose>& poses, const FrameStats& stats) {
        std::fputs(io::poses_json(poses, est.model().path, stats.valid_pixels, files[i], true).c_str(), stdout);
        std::fflush(stdout);
        bar.step();
      });
  return 0;
}

}  // namespace vkpose
