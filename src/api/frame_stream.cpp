// Estimator::estimate_stream: three frames in flight, one per stage (CPU before, GPU, CPU after).
// Frame k lives in slot k % 3, whose buffers (FramePlan, HeadOutputs) are reused three frames
// later; no stage waits for another except at the hand-over after every step. The two CPU steps
// run on the estimator's workers (Impl::workers), the GPU step on the caller's thread.
#include <array>
#include <chrono>
#include <functional>

#include "core/clock.h"
#include "core/error.h"
#include "engine/error.h"
#include "src/api/estimator_impl.h"

namespace vkpose {
namespace {


struct InFlight {
  size_t index = 0;
  int width = 0, height = 0;
  FramePlan plan;
  std::vector<HeadOutputs> heads;  // one per window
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
    const CameraIntrinsics camera{f.camera.fx, f.camera.fy, f.camera.cx, f.camera.cy};
    InFlight& out = slots[i % 3];
    const ColorImage color{f.width, f.height, std::move(f.rgb)};
    const bool has_color = !color.rgb.empty();
    try {
      m.check_color_given(has_color);
    } catch (const Error& e) {
      throw Error("frame " + std::to_string(i) + ": " + e.what());
    }
    const DepthImage depth{f.width, f.height, std::move(f.depth)};
    out.index = i;
    out.width = f.width, out.height = f.height;
    out.stats = {};
    m.search->plan(*m.estimator, depth, camera, f.scale_mm, has_color ? &color : nullptr, out.plan);
    out.stats.valid_pixels = out.plan.windows.empty() ? 0 : out.plan.windows[0].prepared.valid_pixels;
    out.stats.windows = int(out.plan.windows.size());
    out.stats.cpu_before_ms = ms_since(start);
  };
  auto gpu = [&](InFlight& f) {
    try {
      m.run_network(f.plan, f.heads, &f.stats.gpu_ms);
    } catch (const DeviceError& e) {  // the same error, naming the frame
      rethrow_prefixed(e, "frame " + std::to_string(f.index) + ": ");
    }
  };
  auto after = [&](InFlight& f) {  // voting, fit, refinement, verification, the caller's callback
    const auto start = Clock::now();
    std::vector<Pose> poses;
    for (const VerifiedPose& p : m.search->finish(f.plan, f.heads, m.workers))
      poses.push_back(to_public(p, f.plan, f.width, f.height));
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
  WorkerPool::Task finishing;
  if (count) before(0);
  for (size_t k = 0; k < count; ++k) {
    WorkerPool::Task next;
    if (k + 1 < count) next = m.workers.run_async([&before, k] { before(k + 1); });
    std::exception_ptr failed;
    try {
      gpu(slots[k % 3]);
    } catch (...) {
      failed = std::current_exception();
    }
    // Wait for both CPU steps before anything is rethrown: they reference this frame's locals.
    try {
      next.wait();
    } catch (...) {
      if (!failed) failed = std::current_exception();
    }
    try {
      finishing.wait();
    } catch (...) {
      if (!failed) failed = std::current_exception();
    }
    if (failed) std::rethrow_exception(failed);
    finishing = m.workers.run_async([&after, &slot = slots[k % 3]] { after(slot); });
  }
  finishing.wait();
}

}  // namespace vkpose
