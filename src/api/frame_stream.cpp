// Estimator::estimate_stream: three frames in flight, one per stage (CPU before, GPU, CPU after).
// Frame k lives in slot k % 3, whose buffers (PreparedFrame, HeadOutputs) are reused three frames
// later; no stage waits for another except at the hand-over after every step.
#include <array>
#include <chrono>
#include <functional>
#include <future>

#include "engine/error.h"
#include "src/api/estimator_impl.h"

namespace vkpose {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

struct InFlight {
  size_t index = 0;
  PreparedFrame prepared;
  ColorImage color;  // colour models: the frame's colour image at the model's input size
  bool has_color = false;
  HeadOutputs heads;
  FrameStats stats;
};

}  // namespace

void Estimator::estimate_stream(size_t count, const FrameLoader& load, const FrameDone& done, bool overlap) {
  Impl& m = *impl_;
  std::array<InFlight, 3> slots;
  auto before = [&](size_t i) {  // load + CPU preprocessing into slot i % 3
    const auto start = Clock::now();
    StreamFrame f = load(i);
    if (f.width <= 0 || f.height <= 0 || f.depth.size() != size_t(f.width) * size_t(f.height))
      throw Error("frame " + std::to_string(i) + ": a " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                  " depth image with " + std::to_string(f.depth.size()) + " values");
    if (!f.rgb.empty() && f.rgb.size() != size_t(f.width) * size_t(f.height) * 3)
      throw Error("frame " + std::to_string(i) + ": a colour image of " + std::to_string(f.rgb.size()) +
                  " bytes for a " + std::to_string(f.width) + "x" + std::to_string(f.height) + " depth image (RGB: " +
                  std::to_string(size_t(f.width) * size_t(f.height) * 3) + ")");
    CameraIntrinsics camera{f.camera.fx, f.camera.fy, f.camera.cx, f.camera.cy};
    InFlight& out = slots[i % 3];
    const ColorRgb8 rgb{f.rgb.data(), f.width, f.height};
    out.has_color = !f.rgb.empty();
    const DepthImage input =
        m.model_input(std::move(f.depth), f.width, f.height, camera, out.has_color ? &rgb : nullptr, &out.color);
    out.index = i;
    out.stats = {};
    m.estimator->prepare(input, camera, f.scale_mm, nullptr, out.prepared);
    out.stats.valid_pixels = out.prepared.valid_pixels;
    out.stats.cpu_before_ms = ms_since(start);
  };
  auto gpu = [&](InFlight& f) {
    const auto start = Clock::now();
    FrameInputs in;
    in.color = f.has_color ? &f.color : nullptr;
    f.heads = m.estimator->run_network(f.prepared, in);
    f.stats.gpu_ms = ms_since(start);
  };
  auto after = [&](InFlight& f) {  // voting, fit, the caller's callback
    const auto start = Clock::now();
    std::vector<Pose> poses;
    for (const ObjectPose& p : m.estimator->recover(f.heads)) poses.push_back(to_public(p));
    f.stats.cpu_after_ms = ms_since(start);
    f.stats.total_ms = f.stats.cpu_before_ms + f.stats.gpu_ms + f.stats.cpu_after_ms;
    m.last = f.stats;
    done(f.index, poses, f.stats);
  };
  if (!overlap) {
    for (size_t i = 0; i < count; ++i) {
      before(i);
      gpu(slots[i % 3]);
      after(slots[i % 3]);
    }
    return;
  }
  // Step k: the GPU runs frame k here while frame k+1 is prepared and frame k-1 finished; frame
  // k+1's slot held frame k-2, finished in the step before.
  std::future<void> finishing;
  if (count) before(0);
  for (size_t k = 0; k < count; ++k) {
    std::future<void> next;
    if (k + 1 < count) next = std::async(std::launch::async, before, k + 1);
    std::exception_ptr failed;
    try {
      gpu(slots[k % 3]);
    } catch (...) {
      failed = std::current_exception();
    }
    // Join both helpers before anything is rethrown: they reference this frame's locals.
    try {
      if (next.valid()) next.get();
    } catch (...) {
      if (!failed) failed = std::current_exception();
    }
    try {
      if (finishing.valid()) finishing.get();
    } catch (...) {
      if (!failed) failed = std::current_exception();
    }
    if (failed) std::rethrow_exception(failed);
    finishing = std::async(std::launch::async, after, std::ref(slots[k % 3]));
  }
  if (finishing.valid()) finishing.get();
}

}  // namespace vkpose
