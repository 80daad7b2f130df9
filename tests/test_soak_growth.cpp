// The soak's growth (src/cli/soak.h): memory's floor, so that a leak fails the soak and the
// transient memory of a frame in flight when a sample is taken does not.
#include <gtest/gtest.h>

#include <cmath>

#include "src/cli/soak.h"

namespace vkpose {
namespace {

// The growth of `vkpose bench --soak 300 --soak-warmup 100` sampled after every frame, RSS
// `rss(frame)`, staging memory `staging(frame)`, 10 threads (`threads_at_195` at frame 195).
template <class Rss, class Staging>
SoakGrowth soak_of(Rss rss, Staging staging, int threads_at_195 = 10) {
  SoakFloors floors(100, 300);
  for (size_t frame = 1; frame <= 300; ++frame)
    floors.add({frame, rss(frame), 64.0, staging(frame), frame == 195 ? threads_at_195 : 10});
  return floors.growth();
}
double no_staging(size_t) { return 16.0; }

TEST(SoakGrowth, ALeakRaisesTheFloor) {
  // 10 KiB a frame under 1.5 MiB of noise: the floor of frames 201-300 is 1 MiB above 100-200's.
  const SoakGrowth g =
      soak_of([](size_t f) { return 190.0 + f * 0.01 + 1.5 * std::fabs(std::sin(f * 1.7)); }, no_staging);
  EXPECT_GT(g.rss_mib, 0.95);
  EXPECT_LT(g.rss_mib, 1.1);
}

TEST(SoakGrowth, AFrameInFlightIsNotGrowth) {
  // RSS moving between 190 and 192.2 MiB with no trend, as a measured soak on this machine did
  // (its highest sample less the warm-up's: 2.01 MiB).
  const SoakGrowth g = soak_of([](size_t f) { return 190.0 + 2.2 * std::fabs(std::sin(f * 0.9)); }, no_staging);
  EXPECT_LT(g.rss_mib, 0.1);  // the two halves' lowest samples of the noise: 0.010 and 0.101 above 190
  EXPECT_EQ(g.device_mib, 0.0);
  EXPECT_EQ(g.threads, 0);
}

TEST(SoakGrowth, OneMoreThreadAnywhereCounts) {
  EXPECT_EQ(soak_of([](size_t) { return 190.0; }, no_staging, 11).threads, 1);
}

TEST(SoakGrowth, DeviceMemoryCountsStagingToo) {
  const SoakGrowth g = soak_of([](size_t) { return 190.0; }, [](size_t f) { return f > 200 ? 24.0 : 16.0; });
  EXPECT_EQ(g.device_mib, 8.0);
  EXPECT_EQ(g.rss_mib, 0.0);
}

TEST(SoakGrowth, TheWarmUpIsNotCounted) {
  // Growth before frame 100 (caches, arenas) is the warm-up's.
  EXPECT_EQ(soak_of([](size_t f) { return f < 100 ? 100.0 + f : 200.0; }, no_staging).rss_mib, 0.0);
}

TEST(SoakGrowth, NothingIsMeasuredUntilTheLaterHalfHasASample) {
  SoakFloors floors(100, 300);
  floors.add({100, 190.0, 64, 16, 10});
  floors.add({200, 250.0, 64, 16, 12});  // frame 200: the earlier half's last
  EXPECT_EQ(floors.growth().threads, 0);
  EXPECT_EQ(floors.growth().rss_mib, 0.0);
  floors.add({201, 250.0, 64, 16, 12});
  EXPECT_EQ(floors.growth().threads, 2);
  EXPECT_EQ(floors.growth().rss_mib, 60.0);
}

}  // namespace
}  // namespace vkpose
