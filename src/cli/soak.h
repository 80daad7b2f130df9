// vkpose bench --soak N: N frames of one depth image through the public streaming API
// (Estimator::estimate_stream, overlapped) on one estimator, as a robot runs it for days. Reports
// the frame period's p50/p99/max after the warm-up, the process's resident memory, the
// estimator's device memory and the process's thread count at intervals, and their growth after
// the warm-up; with a growth limit, memory growing beyond it or any thread more than at the
// warm-up is the command's failure.
#pragma once
#include <cstddef>

#include <vkpose/vkpose.h>

namespace vkpose {

struct SoakSettings {
  size_t frames = 0;
  size_t warmup = 100;         // frames before the baseline sample (caches, arenas, first-time work)
  size_t sample_every = 0;     // 0: frames / 20, at least 1
  double max_growth_mib = -1;  // < 0: report only
};

// Returns the exit code: 1 when a growth limit was given and exceeded (or threads accumulated).
int run_soak(Estimator& estimator, const StreamFrame& frame, const SoakSettings& settings);

}  // namespace vkpose
