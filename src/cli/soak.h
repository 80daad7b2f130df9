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

struct SoakSample {
  size_t frame = 0;  // frames finished
  double rss_mib = 0, device_mib = 0, staging_mib = 0;
  int threads = 0;
};

struct SoakGrowth {
  double rss_mib = 0, device_mib = 0;  // device: device + staging memory
  int threads = 0;
};

// Growth from the warm-up on, from a sample after every frame. Memory: its floor, the lowest value
// over the later half of the frames after the warm-up less the lowest over the earlier half
// (the warm-up's sample included), because a sample taken while a frame is in flight holds that
// frame's transient memory (RSS moves by 1-2 MiB between samples of a soak that does not grow)
// and only a leak raises the floor. Threads: the most of any sample less those at the warm-up.
class SoakFloors {
 public:
  SoakFloors(size_t warmup, size_t frames) : warmup_(warmup), middle_(warmup + (frames - warmup) / 2) {}
  void add(const SoakSample& m);  // samples before frame `warmup` are ignored
  SoakGrowth growth() const;  // zero until both halves have a sample

 private:
  struct Floor {
    double rss = 0, device = 0;
    bool seen = false;
  };
  size_t warmup_, middle_;
  Floor earlier_, later_;
  int threads_at_warmup_ = 0, most_threads_ = 0;
};

// Returns the exit code: 1 when a growth limit was given and exceeded (or threads accumulated).
int run_soak(Estimator& estimator, const StreamFrame& frame, const SoakSettings& settings);

}  // namespace vkpose
