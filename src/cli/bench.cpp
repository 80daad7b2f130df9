// vkpose bench: frames per second over K frames of one depth image, one frame after another and
// as the three-stage pipeline (Estimator::estimate_stream), in the same run; then the per-stage
// and per-op times of one frame.
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include <vkpose/io.h>
#include <vkpose/vkpose.h>

#include "src/cli/commands.h"
#include "src/cli/depth_frames.h"

namespace vkpose {

int cmd_bench(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--frames", "--device", "--precision", "--fit", "--crop"});
  const int frames = int(o.integer("--frames", 5, 1, 1000000));
  const io::Camera camera = io::read_camera(o.required("--camera"));
  const io::DepthFile depth = io::read_depth_png(o.required("--depth"));
  io::check_camera_size(camera, depth.width, depth.height);
  std::optional<io::ColorFile> color;  // colour models only
  if (o.has("--color")) color = io::read_color_png(o.get("--color"));
  const double given_scale_mm = o.number("--depth-scale", 0);  // before the device starts: errors first
  Estimator est(o.required("--model"), estimator_settings(o, true));
  check_color_option(est.model(), color.has_value());
  const double scale_mm = o.has("--depth-scale") ? given_scale_mm : est.model().depth_unit_mm;
  const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
  const ColorRgb8* rgb_ptr = color ? &rgb : nullptr;
  est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);  // warm-up: pipeline compilation
  auto load = [&](size_t) {
    return StreamFrame{depth.data, depth.width, depth.height, scale_mm, camera.intrinsics,
                       color ? color->rgb : std::vector<uint8_t>{}};
  };
  FrameStats sum;
  auto add = [&](size_t, const std::vector<Pose>&, const FrameStats& s) {
    sum.cpu_before_ms += s.cpu_before_ms / frames, sum.gpu_ms += s.gpu_ms / frames;
    sum.cpu_after_ms += s.cpu_after_ms / frames, sum.total_ms += s.total_ms / frames;
  };
  // Serial, overlapped, overlapped, serial: a drift of the machine's load cancels out.
  double wall_ms[2] = {0, 0};
  std::string runs[2];
  for (int overlap : {0, 1, 1, 0}) {
    const auto start = std::chrono::steady_clock::now();
    est.estimate_stream(size_t(frames), load, add, overlap == 1);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    wall_ms[overlap] += ms / 2;
    char run[32];
    std::snprintf(run, sizeof run, "%s%.3f", runs[overlap].empty() ? "" : ", ", 1000.0 * frames / ms);
    runs[overlap] += run;
  }
  std::printf("%s, %dx%d, %d points, %d frames per run:\n", est.device_name().c_str(), depth.width, depth.height,
              est.model().points, frames);
  std::printf("  one frame after another: %.3f frames/s (%.1f ms per frame; runs: %s frames/s)\n",
              1000.0 * frames / wall_ms[0], wall_ms[0] / frames, runs[0].c_str());
  std::printf("  overlapped (CPU steps of k+1 and k-1 during the GPU work of k): %.3f frames/s (%.1f ms per frame; "
              "runs: %s frames/s)\n", 1000.0 * frames / wall_ms[1], wall_ms[1] / frames, runs[1].c_str());
  std::printf("  mean per frame over the four runs: CPU before %.1f ms, GPU %.1f ms, CPU after %.1f ms\n\n",
              sum.cpu_before_ms / 4, sum.gpu_ms / 4, sum.cpu_after_ms / 4);
  est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);
  std::printf("one more frame, %s", est.timings_report().c_str());
  return 0;
}

}  // namespace vkpose
