// The soak's growth (src/cli/soak.h): memory's floor, so that a leak fails the soak and the
// transient memory of a frame in flight when a sample is taken does not.
#include <gtest/gtest.h>

#include "src/cli/soak.h"

namespace vkpose {
namespace {

// The samples of `vkpose bench --soak 300 --soak-warmup 100`: every 15 frames and the warm-up's,
// RSS from `rss(frame)`, 10 threads (`threads_at_195` at frame 195).
template <class F>
std::vector<SoakSample> series(F rss, int threads_at_195 = 10) {
  std::vector<SoakSample> out;
  for (size_t frame = 15; frame <= 300; frame += 15) {
    if (frame == 105) out.push_back({100, rss(100), 64.0, 16.0, 10});
    out.push_back({frame, rss(frame), 64.0, 16.0, frame == 195 ? threads_at_195 : 10});
  }
  return out;
}

TEST(SoakGrowth, ALeakRaisesTheFloor) {
  // 10 KiB a frame with 1.5 MiB of noise on top: 200 frames after the warm-up.
  const SoakGrowth g = growth_after_warmup(series([](size_t f) { return 190.0 + f * 0.01 + (f % 2 ? 1.5 : 0.0); }), 100);
  EXPECT_GT(g.rss_mib, 1.0);
  EXPECT_LT(g.rss_mib, 2.0);
}

TEST(SoakGrowth, AFrameInFlightIsNotGrowth) {
  // The soak of this machine that failed CI by the old measure (the highest sample less the
  // warm-up's): RSS moving between 190.1 and 192.2 MiB with no trend.
  const double rss[] = {188.4, 189.3, 189.0, 189.5, 190.4, 190.3, 190.1, 190.2, 192.2, 190.8, 191.0, 190.9,
                        190.9, 190.1, 190.2, 190.6, 190.0, 190.5, 190.2, 190.4, 190.3};
  size_t i = 0;
  const SoakGrowth g = growth_after_warmup(series([&](size_t) { return rss[i++]; }), 100);
  EXPECT_LT(g.rss_mib, 0.5);
  EXPECT_EQ(g.device_mib, 0.0);
  EXPECT_EQ(g.threads, 0);
}

TEST(SoakGrowth, OneMoreThreadAnywhereCounts) {
  EXPECT_EQ(growth_after_warmup(series([](size_t) { return 190.0; }, 11), 100).threads, 1);
}

TEST(SoakGrowth, DeviceMemoryCountsStagingToo) {
  auto s = series([](size_t) { return 190.0; });
  for (SoakSample& m : s)
    if (m.frame >= 150) m.staging_mib += 8;  // from the earlier half on: the later half's floor is 8 up
  EXPECT_EQ(growth_after_warmup(s, 100).device_mib, 8.0);
}

TEST(SoakGrowth, TooFewSamplesMeasureNothing) {
  EXPECT_EQ(growth_after_warmup({{100, 190.0, 64, 16, 10}}, 100).rss_mib, 0.0);
  EXPECT_EQ(growth_after_warmup({{50, 190.0, 64, 16, 10}, {60, 300.0, 64, 16, 10}}, 100).rss_mib, 0.0);
}

}  // namespace
}  // namespace vkpose
