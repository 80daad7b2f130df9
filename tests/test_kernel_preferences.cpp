// Device policy as data (engine/kernel_preferences.*): which record lavapipe, each device profile
// and an unknown GPU get, and per-shape GEMM tiles replacing the rule.
#include <cstdlib>

#include "engine/device.h"
#include "engine/device_profiles.h"
#include "engine/ops/gemm.h"
#include "engine/ops/read_path.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

DeviceCaps caps_of(VkDriverId driver) {
  DeviceCaps c;
  c.driver_id = driver;
  c.preferences = kernel_preferences_for(c);
  return c;
}

TEST(KernelPreferences, LavapipeGetsItsRecord) {
  const KernelPreferences k = caps_of(VK_DRIVER_ID_MESA_LLVMPIPE).preferences;
  EXPECT_EQ(k.device_class, "lavapipe");
  EXPECT_EQ(k.gemm_tile_rule, GemmTileRule::Cpu);
  EXPECT_EQ(k.read_path, ReadPath::Texel);
  EXPECT_EQ(k.attention_queries, AttentionQueries::WindowRow);
  EXPECT_TRUE(k.winograd_3x3);
  EXPECT_FALSE(k.fp16_storage);
  EXPECT_TRUE(k.gemm_tiles.empty());
}

// lavapipe's record follows its Mesa release (driverInfo): from 25 the tile rule for fetch calls.
TEST(KernelPreferences, LavapipeFromMesa25GetsTheFetchCallRecord) {
  for (auto [info, want] : {std::pair{"Mesa 22.3.6 (LLVM 15.0.6)", "lavapipe"}, {"Mesa 24.2.8-1 (LLVM 18.1.8)", "lavapipe"},
                            {"Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)", "lavapipe-mesa25"}, {"Mesa 26.1.0 (LLVM 20.1.0)", "lavapipe-mesa25"},
                            {"", "lavapipe"}}) {
    DeviceCaps c;
    c.driver_id = VK_DRIVER_ID_MESA_LLVMPIPE;
    c.driver_info = info;
    const KernelPreferences k = kernel_preferences_for(c);
    EXPECT_EQ(k.device_class, want) << info;
    EXPECT_EQ(k.gemm_tile_rule, k.device_class == "lavapipe" ? GemmTileRule::Cpu : GemmTileRule::CpuFetchCalls) << info;
    EXPECT_EQ(k.read_path, ReadPath::Texel);
    EXPECT_EQ(k.attention_queries, AttentionQueries::WindowRow);
  }
  DeviceCaps radv;
  radv.driver_id = VK_DRIVER_ID_MESA_RADV;
  radv.driver_info = "Mesa 25.0.7";
  EXPECT_EQ(kernel_preferences_for(radv).device_class, "gpu");
}

// The fetch-call rule changes only wide problems' tiles: 16 rows of 16 invocations, the same
// 128 columns; narrow, 96-column and small problems keep lavapipe's tiles.
TEST(KernelPreferences, FetchCallRuleShrinksOnlyWideTiles) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  DeviceCaps old_mesa, mesa25;
  old_mesa.preferences = kernel_preferences_of_class("lavapipe");
  mesa25.preferences = kernel_preferences_of_class("lavapipe-mesa25");
  for (GemmShape s : {GemmShape{1024, 1024, 1024}, GemmShape{19200, 384, 96}, GemmShape{19200, 256, 2304, 9},
                      GemmShape{1200, 384, 1536, 1, 36}}) {
    const GemmTiling t = GemmTiling::for_problem(mesa25, s);
    EXPECT_EQ(t.str(), "TM16 TN4=2 XC16 L16 U2") << s.M << "x" << s.N << "x" << s.K;
    EXPECT_EQ(t.cols(), GemmTiling::for_problem(old_mesa, s).cols()) << s.M << "x" << s.N << "x" << s.K;
  }
  for (GemmShape s : {GemmShape{19200, 96, 384}, GemmShape{19200, 288, 96}, GemmShape{307200, 16, 16},
                      GemmShape{1200, 16, 16}, GemmShape{4800, 128, 32, 9}})
    EXPECT_EQ(GemmTiling::for_problem(mesa25, s), GemmTiling::for_problem(old_mesa, s)) << s.M << "x" << s.N << "x" << s.K;
}

TEST(KernelPreferences, UnknownGpusGetTheDefault) {
  for (VkDriverId d : {VK_DRIVER_ID_NVIDIA_PROPRIETARY, VK_DRIVER_ID_MESA_RADV, VkDriverId(0)}) {
    const KernelPreferences k = caps_of(d).preferences;
    EXPECT_EQ(k.device_class, "gpu") << d;
    EXPECT_EQ(k.gemm_tile_rule, GemmTileRule::Gpu);
    EXPECT_EQ(k.attention_queries, AttentionQueries::One);
    EXPECT_TRUE(k.fp16_storage);
  }
}

// A profile emulated on lavapipe takes the profile's record, not lavapipe's.
TEST(KernelPreferences, EachProfileGetsItsOwnRecord) {
  const DeviceCaps lavapipe = caps_of(VK_DRIVER_ID_MESA_LLVMPIPE);
  for (const DeviceProfile& p : device_profiles()) {
    const KernelPreferences k = apply_device_profile(lavapipe, p).preferences;
    EXPECT_EQ(k.device_class, p.name);
    EXPECT_EQ(k.gemm_tile_rule, GemmTileRule::Gpu) << p.name;
    EXPECT_EQ(k.attention_queries, AttentionQueries::One) << p.name;
    EXPECT_FALSE(k.fp16_storage) << p.name;  // emulated on lavapipe: its fp32-first choice
  }
}

TEST(KernelPreferences, SummaryNamesTheClassAndEveryChoice) {
  KernelPreferences k = caps_of(VK_DRIVER_ID_MESA_LLVMPIPE).preferences;
  k.gemm_tiles[{1200, 384, 1536}] = {8, 2, 1, 64, 1};
  EXPECT_EQ(k.summary(), "'lavapipe': GEMM tiles cpu (+1 per-shape), reads texel buffers, attention queries per "
                         "invocation a window row, 3x3 convolutions Winograd, auto precision fp32 first");
}

TEST(KernelPreferences, PerShapeGemmTileReplacesTheRule) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  for (VkDriverId d : {VK_DRIVER_ID_MESA_LLVMPIPE, VK_DRIVER_ID_NVIDIA_PROPRIETARY}) {
    DeviceCaps c = caps_of(d);
    const GemmShape tuned{1200, 384, 1536}, other{1200, 384, 768};
    const GemmTiling rule = GemmTiling::for_problem(c, tuned), chosen{4, 1, 2, 32, 3};
    ASSERT_FALSE(rule == chosen);
    c.preferences.gemm_tiles[tuned] = chosen;
    EXPECT_EQ(GemmTiling::for_problem(c, tuned), chosen);
    EXPECT_EQ(GemmTiling::for_problem(c, other), GemmTiling::for_problem(caps_of(d), other));
  }
}

// The Context's record is its device class's, and a storage-buffer preference takes the
// storage-buffer path even where texel buffers would fit.
TEST_F(VkTest, ContextCarriesItsDeviceClassRecord) {
  const DeviceCaps& c = ctx().caps();
  EXPECT_EQ(c.preferences.device_class, kernel_preferences_for(c).device_class);
  const std::vector<ReadOperand> small = {{BufferRegion{}, VK_FORMAT_R32G32B32A32_SFLOAT}};
  DeviceCaps storage = c;
  storage.preferences.read_path = ReadPath::Storage;
  if (c.uniform_texel_formats) EXPECT_EQ(choose_read_path(c, small), ReadPath::Texel);
  EXPECT_EQ(choose_read_path(storage, small), ReadPath::Storage);
}

// A per-shape read path replaces the preference, but never lets an operand the device cannot
// view through a texel buffer be read through one.
TEST(KernelPreferences, PerShapeReadPathReplacesThePreference) {
  DeviceCaps c;
  c.uniform_texel_formats = true;
  c.max_texel_buffer_elements = 1 << 20;
  c.preferences.read_path = ReadPath::Storage;
  const std::vector<ReadOperand> small = {{BufferRegion{VK_NULL_HANDLE, 0, 1024}, VK_FORMAT_R32_SFLOAT}};
  const std::vector<ReadOperand> large = {{BufferRegion{VK_NULL_HANDLE, 0, 8u << 20}, VK_FORMAT_R32_SFLOAT}};
  EXPECT_EQ(choose_read_path(c, small), ReadPath::Storage);
  EXPECT_EQ(choose_read_path(c, small, ReadPath::Texel), ReadPath::Texel);
  EXPECT_EQ(choose_read_path(c, large, ReadPath::Texel), ReadPath::Storage);
  EXPECT_EQ(read_path_candidates(c), (std::vector<ReadPath>{ReadPath::Texel, ReadPath::Storage}));
  c.uniform_texel_formats = false;
  EXPECT_EQ(choose_read_path(c, small, ReadPath::Texel), ReadPath::Storage);
  EXPECT_EQ(read_path_candidates(c), std::vector<ReadPath>{ReadPath::Storage});
}

// The tuner's tiles: the rule's first, no duplicates, none past the device's workgroup limits.
TEST(KernelPreferences, GemmCandidatesStartWithTheRuleAndFitTheDevice) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  for (VkDriverId d : {VK_DRIVER_ID_MESA_LLVMPIPE, VK_DRIVER_ID_NVIDIA_PROPRIETARY})
    for (uint32_t limit : {1024u, 64u}) {
      DeviceCaps c = caps_of(d);
      c.max_workgroup_invocations = limit;
      c.max_workgroup_size[0] = 1024;
      const GemmShape s{19200, 384, 1536};
      const std::vector<GemmTiling> tiles = gemm_tile_candidates(c, s);
      ASSERT_FALSE(tiles.empty());
      EXPECT_EQ(tiles[0], GemmTiling::for_problem(c, s));
      for (size_t i = 1; i < tiles.size(); ++i) {
        EXPECT_LE(uint32_t(tiles[i].local), limit) << tiles[i].str();
        for (size_t j = 0; j < i; ++j) EXPECT_FALSE(tiles[i] == tiles[j]) << tiles[i].str();
      }
      if (limit == 1024) {
        EXPECT_GE(tiles.size(), 8u) << d;
      }
    }
}

}  // namespace
}  // namespace vkpose::test
