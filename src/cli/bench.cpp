// vkpose bench: the start-up (estimator creation, first frame), then frames per second over K
// frames of one depth image, one frame after another and as the three-stage pipeline
// (Estimator::estimate_stream), in the same run; the per-stage and per-op times of one frame;
// with --compare-pytorch, the PyTorch reference's forward pass on the same frame, before and after
// vkpose's frames, and the ratio. --soak N instead runs N frames and reports memory growth
// (src/cli/soak.h).
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include <vkpose/io.h>
#include <vkpose/vkpose.h>

#include "core/clock.h"
#include "core/numbers.h"
#include "src/cli/child_process.h"
#include "src/cli/commands.h"
#include "src/cli/depth_frames.h"
#include "src/cli/soak.h"

namespace vkpose {
namespace {

struct PytorchRun {
  std::string table;  // the reference's per-stage table
  double forward_ms = 0;
};

// weights_converter/verification/bench_reference.py on the frame, with OpenBLAS at its best (the two variables
// that force a slower kernel removed for that process alone): its table and median forward pass.
PytorchRun pytorch_forward(const Options& o, const ModelSummary& model, const io::Camera& camera, double scale_mm) {
  char k[160], scale[32];
  std::snprintf(k, sizeof k, "%.17g,%.17g,%.17g,%.17g", camera.intrinsics.fx, camera.intrinsics.fy,
                camera.intrinsics.cx, camera.intrinsics.cy);
  std::snprintf(scale, sizeof scale, "%.17g", scale_mm);
  const std::string out = run_and_capture(
      {o.get("--python", VKPOSE_PYTHON), o.get("--pytorch-script", VKPOSE_BENCH_REFERENCE), o.get("--compare-pytorch"),
       "--config", model.config, "--frame", o.get("--depth"), "--camera", k, "--depth-scale", scale, "--threads", "2",
       "--repeat", "3", "--text"},
      {"OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"});
  const size_t last = out.rfind("forward_ms ");
  PytorchRun r;
  if (last == std::string::npos || !parse_decimal(out.substr(last + 11, out.find('\n', last) - last - 11), &r.forward_ms))
    throw std::runtime_error("--compare-pytorch: the reference printed no 'forward_ms' line:\n" + out);
  r.table = out.substr(0, last);
  return r;
}

}  // namespace

int cmd_bench(const std::vector<std::string>& args) {
  const auto process_start = Clock::now();
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--frames", "--device", "--precision",
                   "--fit", "--crop", "--refine", "--windows", "--hypotheses", "--compare-pytorch", "--python", "--pytorch-script",
                   "--soak", "--soak-warmup", "--max-growth-mib", "--tuning"},
            {"--no-tuning"});
  const int frames = int(o.integer("--frames", 5, 1, 1000000));
  const io::Camera camera = io::read_camera(o.required("--camera"));
  const io::DepthFile depth = io::read_depth_png(o.required("--depth"));
  io::check_camera_size(camera, depth.width, depth.height);
  std::optional<io::ColorFile> color;  // colour models only
  if (o.has("--color")) color = io::read_color_png(o.get("--color"));
  if (o.has("--compare-pytorch") && color) throw std::runtime_error("--compare-pytorch takes depth-only models, not --color");
  SoakSettings soak;
  soak.frames = size_t(o.integer("--soak", 0, 1, 100000000));
  soak.warmup = size_t(o.integer("--soak-warmup", 100, 0, 100000000));
  soak.max_growth_mib = o.number("--max-growth-mib", -1);
  if (soak.frames && o.has("--compare-pytorch")) throw std::runtime_error("--soak and --compare-pytorch are separate runs");
  const double given_scale_mm = o.number("--depth-scale", 0);  // before the device starts: errors first
  const auto create_start = Clock::now();
  Estimator est(o.required("--model"), estimator_settings(o, true));
  const double create_ms = ms_since(create_start);
  check_color_option(est.model(), color.has_value());
  const double scale_mm = o.has("--depth-scale") ? given_scale_mm : est.model().depth_unit_mm;
  const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
  const ColorRgb8* rgb_ptr = color ? &rgb : nullptr;
  est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);  // the first frame: pipeline compilation
  const double first_frame_ms = est.last_frame().total_ms, to_first_pose_ms = ms_since(process_start);
  if (soak.frames)
    return run_soak(est, StreamFrame{depth.data, depth.width, depth.height, scale_mm, camera.intrinsics,
                                     color ? color->rgb : std::vector<uint8_t>{}}, soak);
  // The reference runs before and after vkpose's frames and the ratio takes the mean of the two:
  // on a shared machine whose speed drifts over minutes, both sides then see the same average.
  const bool compare = o.has("--compare-pytorch");
  PytorchRun pytorch[2];
  if (compare) pytorch[0] = pytorch_forward(o, est.model(), camera, scale_mm);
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
    const auto start = Clock::now();
    est.estimate_stream(size_t(frames), load, add, overlap == 1);
    const double ms = ms_since(start);
    wall_ms[overlap] += ms / 2;
    char run[32];
    std::snprintf(run, sizeof run, "%s%.3f", runs[overlap].empty() ? "" : ", ", 1000.0 * frames / ms);
    runs[overlap] += run;
  }
  std::printf("%s, %dx%d, %d points, %d frames per run:\n  driver: %s\n", est.device_name().c_str(), depth.width,
              depth.height, est.model().points, frames, est.driver_description().c_str());
  std::printf("  tuning: %s\n", est.tuning_report().c_str());
  std::printf("  start-up: estimator created in %.0f ms (device, pipelines, weights), first frame %.0f ms, "
              "first pose %.0f ms after the command started\n", create_ms, first_frame_ms, to_first_pose_ms);
  std::printf("  one frame after another: %.3f frames/s (%.1f ms per frame; runs: %s frames/s)\n",
              1000.0 * frames / wall_ms[0], wall_ms[0] / frames, runs[0].c_str());
  std::printf("  overlapped (CPU steps of k+1 and k-1 during the GPU work of k): %.3f frames/s (%.1f ms per frame; "
              "runs: %s frames/s)\n", 1000.0 * frames / wall_ms[1], wall_ms[1] / frames, runs[1].c_str());
  std::printf("  mean per frame over the four runs: CPU before %.1f ms, GPU %.1f ms, CPU after %.1f ms\n\n",
              sum.cpu_before_ms / 4, sum.gpu_ms / 4, sum.cpu_after_ms / 4);
  est.estimate(depth.view(scale_mm), camera.intrinsics, rgb_ptr);
  std::printf("one more frame, %s", est.timings_report().c_str());
  if (compare) {
    pytorch[1] = pytorch_forward(o, est.model(), camera, scale_mm);
    const double vkpose_ms = wall_ms[0] / frames, pytorch_ms = (pytorch[0].forward_ms + pytorch[1].forward_ms) / 2;
    std::printf("\nbefore vkpose's frames, %safter them, %s", pytorch[0].table.c_str(), pytorch[1].table.c_str());
    std::printf("vkpose whole frame (depth to poses, one frame after another): %.1f ms; PyTorch forward pass: %.1f ms "
                "(mean of %.1f before and %.1f after)\n",
                vkpose_ms, pytorch_ms, pytorch[0].forward_ms, pytorch[1].forward_ms);
    std::printf("ratio (vkpose / PyTorch): %.3f on %s, driver %s\n", vkpose_ms / pytorch_ms, est.device_name().c_str(),
                est.driver_description().c_str());
  }
  return 0;
}

}  // namespace vkpose
