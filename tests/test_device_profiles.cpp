// Device profiles (engine/device_profiles.*): the table, the clamping of the capability record,
// the recorder's per-dispatch limit checks, and submissions split by the work budget.
#include <cmath>
#include <set>

#include "engine/device_profiles.h"
#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "engine/ops/read_path.h"
#include "tests/reference_ops.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

ContextOptions with_profile(const std::string& name) {
  ContextOptions o = ContextOptions::from_environment();
  o.profile = name;
  return o;
}

TEST(DeviceProfiles, TableHasTheIssuesDevicesWithPlausibleNumbers) {
  std::set<std::string> names;
  for (const DeviceProfile& p : device_profiles()) {
    EXPECT_TRUE(names.insert(p.name).second) << "duplicate " << p.name;
    EXPECT_GE(p.api_version, VK_API_VERSION_1_1) << p.name;
    // Every profile is at least the specification's minimum (vulkan-1.1-minimum is exactly it).
    EXPECT_GE(p.max_storage_buffer_range, 1ull << 27) << p.name;
    EXPECT_GE(p.max_texel_buffer_elements, 65536u) << p.name;
    EXPECT_GE(p.max_push_constants_size, 128u) << p.name;
    EXPECT_GE(p.max_shared_memory, 16384u) << p.name;
    EXPECT_GE(p.max_workgroup_invocations, 128u) << p.name;
    EXPECT_GE(p.max_per_stage_storage_buffers, 4u) << p.name;
    EXPECT_TRUE(p.subgroup_ops & VK_SUBGROUP_FEATURE_BASIC_BIT) << p.name;
    EXPECT_TRUE(p.subgroup_stages & VK_SHADER_STAGE_COMPUTE_BIT) << p.name;
    EXPECT_GT(p.submission_budget_ms, 0) << p.name;
    EXPECT_GT(p.work_gflops, 0) << p.name;
    EXPECT_GT(p.memory_budget_bytes, 0u) << p.name;
  }
  for (const char* want : {"rpi4", "rpi5", "mali-g610", "adreno-740", "jetson-orin", "radv-rdna3", "intel-anv",
                           "vulkan-1.1-minimum"})
    EXPECT_TRUE(names.count(want)) << want;
}

TEST(DeviceProfiles, UnknownNameListsTheValidOnes) {
  try {
    find_device_profile("rpi3");
    FAIL() << "accepted an unknown profile";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("VKPOSE_DEVICE_PROFILE=rpi3"), std::string::npos) << m;
    for (const DeviceProfile& p : device_profiles()) EXPECT_NE(m.find(p.name), std::string::npos) << m;
  }
}

TEST(DeviceProfiles, ClampsLimitsAndAndsFeatures) {
  DeviceCaps big;
  big.api_version = VK_API_VERSION_1_3;
  big.max_storage_buffer_range = big.max_texel_buffer_elements = ~0ull;
  big.max_push_constants_size = big.max_shared_memory = big.max_workgroup_invocations = ~0u;
  for (int i = 0; i < 3; ++i) big.max_workgroup_count[i] = big.max_workgroup_size[i] = ~0u;
  big.max_per_stage_storage_buffers = big.max_per_stage_sampled_images = big.max_bound_descriptor_sets = ~0u;
  big.subgroup_ops = ~0u;
  big.subgroup_stages = ~0u;
  big.storage_buffer_16bit = big.shader_float16 = true;
  big.driver_id = VK_DRIVER_ID_MESA_LLVMPIPE;
  big.preferences = kernel_preferences_for(big);
  const DeviceProfile& rpi4 = find_device_profile("rpi4");
  DeviceCaps c = apply_device_profile(big, rpi4);
  EXPECT_EQ(c.profile, "rpi4");
  EXPECT_EQ(c.api_version, rpi4.api_version);
  EXPECT_EQ(c.max_storage_buffer_range, rpi4.max_storage_buffer_range);
  EXPECT_EQ(c.max_shared_memory, 16384u);
  EXPECT_EQ(c.max_workgroup_invocations, 256u);
  EXPECT_EQ(c.max_per_stage_storage_buffers, 8u);
  EXPECT_EQ(c.subgroup_ops, VkSubgroupFeatureFlags(VK_SUBGROUP_FEATURE_BASIC_BIT));
  EXPECT_TRUE(c.storage_buffer_16bit);
  EXPECT_FALSE(c.shader_float16);
  EXPECT_EQ(c.preferences.device_class, "rpi4");  // the emulated driver's paths, not lavapipe's
  EXPECT_DOUBLE_EQ(c.submission_budget_ms, rpi4.submission_budget_ms);

  DeviceCaps small = big;  // a real device below the profile keeps its own limits
  small.max_storage_buffer_range = 1 << 20;
  small.api_version = VK_API_VERSION_1_1;
  small.storage_buffer_16bit = false;
  c = apply_device_profile(small, find_device_profile("radv-rdna3"));
  EXPECT_EQ(c.max_storage_buffer_range, 1u << 20);
  EXPECT_EQ(c.api_version, VK_API_VERSION_1_1);
  EXPECT_FALSE(c.storage_buffer_16bit);
}

TEST(DeviceProfiles, ClampsShaderTypesAndTimestamps) {
  DeviceCaps big;  // lavapipe has every one of them
  big.api_version = VK_API_VERSION_1_3;
  big.shader_int8 = big.shader_int16 = big.shader_int64 = big.shader_float64 = big.timestamps = true;
  DeviceCaps c = apply_device_profile(big, find_device_profile("rpi4"));  // V3DV: none of the types
  EXPECT_FALSE(c.shader_int8 || c.shader_int16 || c.shader_int64 || c.shader_float64);
  EXPECT_TRUE(c.timestamps);
  c = apply_device_profile(big, find_device_profile("mali-g610"));  // PanVK: no fp64, no timestamps
  EXPECT_TRUE(c.shader_int16 && c.shader_int64);
  EXPECT_FALSE(c.shader_float64 || c.timestamps);
  EXPECT_FALSE(c.shader_int8);  // shaderInt8 is enabled through Vulkan 1.2 only; the profile is 1.1
  DeviceCaps none;  // a device without them keeps none under any profile
  for (const DeviceProfile& p : device_profiles()) {
    c = apply_device_profile(none, p);
    EXPECT_FALSE(c.shader_int8 || c.shader_int16 || c.shader_int64 || c.shader_float64 || c.timestamps) << p.name;
  }
}

TEST(DeviceProfiles, MaliG610ReadsLargeOperandsThroughStorageBuffers) {
  // PanVK 24.3-25.x: 65,536 texels per texel buffer, so an R32F operand of more takes the
  // storage-buffer variant, as on the board.
  DeviceCaps big;
  big.api_version = VK_API_VERSION_1_3;
  big.max_texel_buffer_elements = ~0ull;
  big.uniform_texel_formats = big.uniform_texel_formats_f16 = true;
  const DeviceCaps c = apply_device_profile(big, find_device_profile("mali-g610"));
  EXPECT_EQ(c.max_texel_buffer_elements, 65536u);
  BufferRegion at_limit, over;
  at_limit.size = 65536 * 4, over.size = 65537 * 4;
  EXPECT_EQ(choose_read_path(c, {{at_limit, VK_FORMAT_R32_SFLOAT}}), ReadPath::Texel);
  EXPECT_EQ(choose_read_path(c, {{over, VK_FORMAT_R32_SFLOAT}}), ReadPath::Storage);
  EXPECT_EQ(choose_read_path(big, {{over, VK_FORMAT_R32_SFLOAT}}), ReadPath::Texel);
}

TEST(DeviceProfiles, OnlyJetsonOrinIsUnverified) {
  for (const DeviceProfile& p : device_profiles()) EXPECT_EQ(p.verified, std::string(p.name) != "jetson-orin") << p.name;
}

TEST_F(VkTest, ProfileContextSeesTheProfilesLimits) {
  Context c(with_profile("vulkan-1.1-minimum"));
  EXPECT_EQ(c.caps().profile, "vulkan-1.1-minimum");
  EXPECT_LE(c.caps().max_storage_buffer_range, 1ull << 27);
  EXPECT_LE(c.caps().max_texel_buffer_elements, 65536u);
  EXPECT_EQ(c.caps().max_workgroup_invocations, std::min(128u, ctx().caps().max_workgroup_invocations));
  EXPECT_NE(c.caps().summary().find("emulating device profile 'vulkan-1.1-minimum'"), std::string::npos);
  for (const std::string& m : c.take_validation_messages()) ADD_FAILURE() << m;
}

TEST_F(VkTest, RecorderRejectsWhatTheProfilesDeviceWould) {
  Context c(with_profile("vulkan-1.1-minimum"));
  {
    // 2 MiB read as RGBA32F texels: 131072 texels, twice the guaranteed 65536.
    Buffer big = c.allocator().allocate(2 << 20, MemoryKind::Device, "big");
    Buffer out = c.allocator().allocate(1 << 10, MemoryKind::Device, "out");
    struct Push {
      int32_t h, w, c4, tiles_x, tile_row0, band_tiles;
      float alpha;
    } push{};
    const Pipeline& p = c.pipelines().get({"winograd_input", {BindingType::UniformTexel, BindingType::Storage}, sizeof(Push), {64}});
    CommandList cmd(c, "limits", false);
    try {
      cmd.dispatch(p, {{big.region(), Access::Read, BindingType::UniformTexel}, {out.region(), Access::Write}}, &push,
                   sizeof push, {1, 1, 1}, {"conv2d_3x3", "", 0});
      FAIL() << "recorded a binding over maxTexelBufferElements";
    } catch (const Error& e) {
      const std::string m = e.what();
      for (const char* want : {"conv2d_3x3", "winograd_input", "maxTexelBufferElements", "131072", "65536",
                               "vulkan-1.1-minimum"})
        EXPECT_NE(m.find(want), std::string::npos) << want << " missing from: " << m;
    }
    // Exactly the limit is recorded: it applies to the tensor, not to the 256 bytes more that its
    // allocation reserves (Allocator::reserved_bytes; the view covers those only up to the limit).
    Buffer at_limit = c.allocator().allocate(65536 * 16, MemoryKind::Device, "at limit");
    ASSERT_GT(c.allocator().reserved_bytes(65536 * 16), 65536u * 16);
    EXPECT_NO_THROW(cmd.dispatch(p, {{at_limit.region(), Access::Read, BindingType::UniformTexel}, {out.region(), Access::Write}},
                                 &push, sizeof push, {1, 1, 1}, {"conv2d_3x3", "", 0}));
    try {
      cmd.dispatch(p, {{out.region(), Access::Read, BindingType::UniformTexel}, {out.region(), Access::Write}}, &push,
                   sizeof push, {70000, 1, 1}, {"conv2d_3x3", "", 0});
      FAIL() << "recorded a workgroup count over the limit";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("maxComputeWorkGroupCount[0] = 65535"), std::string::npos) << e.what();
    }
  }
  for (const std::string& m : c.take_validation_messages()) ADD_FAILURE() << m;
}

TEST_F(VkTest, WorkBudgetSplitsSubmissionsAndDispatchesWithTheSameResult) {
  const int64_t M = 1000, N = 40, K = 70;  // 5.6 MFLOP: about 1.9 ms at rpi4's 3 GFLOP/s
  const auto a = random_floats(M * K, 201), b = random_floats(K * N, 202);
  ContextOptions o = with_profile("rpi4");
  o.submission_budget_ms = 0.05;  // the GEMM alone is cut into one chunk per workgroup row
  Context c(o);
  {
    Graph g(c, "budget");
    Tensor x = g.input("a", {DType::F32, {M, K}});
    Tensor h = ops::matmul(g, x, g.constant("b", {K, N}, b), {}, {Activation::Relu});
    g.output("y", ops::activate(g, h, {Activation::Relu}));
    auto prog = g.compile();
    EXPECT_GE(prog->chunked_dispatch_count(), 1u);
    EXPECT_GE(prog->submission_count(), 10u);
    prog->write_input("a", a);
    prog->run();
    std::vector<double> want = ref_matmul(a, b, nullptr, M, N, K);
    for (double& v : want) v = std::max(v, 0.0);
    expect_near_all(prog->output_f32("y"), want, 1e-4, 1e-4, "split GEMM");
    prog->run();  // replay of the segmented list
    expect_near_all(prog->output_f32("y"), want, 1e-4, 1e-4, "split GEMM, replayed");
  }
  for (const std::string& m : c.take_validation_messages()) ADD_FAILURE() << m;
}

}  // namespace
}  // namespace vkpose::test
