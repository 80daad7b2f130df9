#include "src/cli/soak.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "src/cli/depth_frames.h"

namespace vkpose {
namespace {

using Clock = std::chrono::steady_clock;

// A /proc file read into `buf` (NUL-terminated) with no allocation: the soak samples after every
// frame, and an ifstream would allocate its buffer each time. Returns false if unreadable.
bool read_proc(const char* path, char* buf, size_t size) {
  const int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const ssize_t n = read(fd, buf, size - 1);
  close(fd);
  if (n <= 0) return false;
  buf[n] = '\0';
  return true;
}

// Resident set size from /proc/self/statm (its second field, in pages).
double resident_mib() {
  char buf[256];
  if (!read_proc("/proc/self/statm", buf, sizeof buf)) return 0;
  char* end = nullptr;
  std::strtoll(buf, &end, 10);  // the total size
  const long long resident = std::strtoll(end, nullptr, 10);
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

// The process's threads: field 20 of /proc/self/stat, the 18th after the command name's closing
// parenthesis (the name may hold spaces); 0 if unreadable.
int thread_count() {
  char buf[1024];
  if (!read_proc("/proc/self/stat", buf, sizeof buf)) return 0;
  const char* p = std::strrchr(buf, ')');
  if (!p) return 0;
  ++p;
  for (int field = 3; field < 20; ++field) {
    while (*p == ' ') ++p;
    while (*p && *p != ' ') ++p;
  }
  return int(std::strtol(p, nullptr, 10));
}

SoakSample sample(const Estimator& est, size_t frame) {
  const MemoryInUse m = est.memory_in_use();
  return {frame, resident_mib(), m.device_bytes / 1048576.0, m.staging_bytes / 1048576.0, thread_count()};
}

double percentile(std::vector<double> v, double p) {  // nearest rank
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t rank = size_t(std::max(1.0, std::ceil(p / 100.0 * double(v.size()))));
  return v[std::min(rank, v.size()) - 1];
}

}  // namespace

void SoakFloors::add(const SoakSample& m) {
  if (m.frame < warmup_) return;
  if (!earlier_.seen) threads_at_warmup_ = m.threads;  // the first sample counted: the warm-up's
  Floor& f = m.frame <= middle_ ? earlier_ : later_;
  const double device = m.device_mib + m.staging_mib;
  f.rss = f.seen ? std::min(f.rss, m.rss_mib) : m.rss_mib;
  f.device = f.seen ? std::min(f.device, device) : device;
  f.seen = true;
  most_threads_ = std::max(most_threads_, m.threads);
}

SoakGrowth SoakFloors::growth() const {
  SoakGrowth g;
  if (!earlier_.seen || !later_.seen) return g;
  g.rss_mib = std::max(0.0, later_.rss - earlier_.rss);
  g.device_mib = std::max(0.0, later_.device - earlier_.device);
  g.threads = std::max(0, most_threads_ - threads_at_warmup_);
  return g;
}

int run_soak(Estimator& est, const StreamFrame& frame, const SoakSettings& s) {
  const size_t every = s.sample_every ? s.sample_every : std::max<size_t>(1, s.frames / 20);
  // The bookkeeping allocates nothing per frame (the /proc reads included): the printed samples (every `every` frames, the
  // warm-up's and the last) are reserved, and the frame periods' list is filled in advance so that
  // its pages are resident before the baseline (100,000 frames: 0.8 MB).
  std::vector<SoakSample> samples;
  samples.reserve(s.frames / every + 2);
  std::vector<double> periods(s.frames > s.warmup ? s.frames - s.warmup : 0, 0.0);  // ms between poses
  SoakFloors floors(s.warmup, s.frames);
  size_t found = 0;
  ProgressBar bar(s.frames);
  Clock::time_point last = Clock::now();
  auto done = [&](size_t i, const std::vector<Pose>& poses, const FrameStats&) {
    const Clock::time_point now = Clock::now();
    if (i >= s.warmup) periods[i - s.warmup] = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    for (const Pose& p : poses) found += p.found;
    const size_t finished = i + 1;
    const SoakSample m = sample(est, finished);
    floors.add(m);
    if (finished == s.warmup || finished % every == 0 || finished == s.frames) samples.push_back(m);
    bar.step();
  };
  if (s.warmup == 0) {  // the baseline: before the first frame
    samples.push_back(sample(est, 0));
    floors.add(samples.back());
  }
  const auto start = Clock::now();
  est.estimate_stream(s.frames, [&](size_t) { return frame; }, done, true);
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  std::printf("%s, soak of %zu frames in %.1f s (%.2f frames/s), %zu poses found\n", est.device_name().c_str(),
              s.frames, wall_s, s.frames / wall_s, found);
  std::printf("  %8s %10s %12s %12s %8s\n", "frame", "RSS MiB", "device MiB", "staging MiB", "threads");
  for (const SoakSample& m : samples)
    std::printf("  %8zu %10.2f %12.2f %12.2f %8d\n", m.frame, m.rss_mib, m.device_mib, m.staging_mib, m.threads);
  if (s.frames <= s.warmup) {
    std::printf("  no growth measured: the soak is not longer than its warm-up of %zu frames\n", s.warmup);
    return 0;
  }
  const SoakGrowth growth = floors.growth();
  const double p50 = percentile(periods, 50), p99 = percentile(periods, 99);
  const double worst = periods.empty() ? 0 : *std::max_element(periods.begin(), periods.end());
  std::printf("  frame period after frame %zu: p50 %.1f ms, p99 %.1f ms (%.2fx p50), max %.1f ms\n", s.warmup, p50, p99,
              p50 > 0 ? p99 / p50 : 0.0, worst);
  std::printf("  growth after frame %zu: RSS %.2f MiB, device memory %.2f MiB, threads %d\n", s.warmup,
              growth.rss_mib, growth.device_mib, growth.threads);
  if (s.max_growth_mib < 0) return 0;
  int failed = 0;
  if (growth.rss_mib > s.max_growth_mib || growth.device_mib > s.max_growth_mib) {
    std::fprintf(stderr, "vkpose: soak: memory grew beyond %.2f MiB after frame %zu (RSS %.2f, device %.2f MiB)\n",
                 s.max_growth_mib, s.warmup, growth.rss_mib, growth.device_mib);
    failed = 1;
  }
  if (growth.threads > 0) {
    std::fprintf(stderr, "vkpose: soak: %d more threads than at frame %zu\n", growth.threads, s.warmup);
    failed = 1;
  }
  return failed;
}

}  // namespace vkpose
