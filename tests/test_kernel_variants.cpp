// The kernel variants a smaller device gets, on this one: every op with a storage-buffer read
// path, without subgroup operations and on folded grids (tests/device_variants.h) against the
// same plain C++ references as the op tests, under the validation layer; the SPIR-V capability
// table and shared-memory sizes read from the modules; the one-line refusal of a kernel the
// device cannot run.
#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/gather.h"
#include "engine/ops/grid.h"
#include "engine/ops/knn.h"
#include "engine/ops/ops.h"
#include "engine/ops/read_path.h"
#include "engine/ops/relative_position.h"
#include "engine/ops/softmax_pool.h"
#include "engine/ops/winograd.h"
#include "engine/requirements.h"
#include "engine/shader_registry.h"
#include "tests/device_variants.h"
#include "tests/normals_graph.h"
#include "tests/reference_ops.h"
#include "tests/reference_points.h"
#include "tests/reference_preprocess.h"
#include "tests/knn_runner.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

const char* const kVariantModules[] = {
    "gemm", "gemm.ssbo", "knn", "knn.ssbo", "knn.nosubgroup", "knn.ssbo.nosubgroup", "knn_brute_force",
    "knn_brute_force.ssbo.nosubgroup", "preprocess_normal_angles", "preprocess_normal_angles.nosubgroup",
    "preprocess_normal_angles.ssbo.nosubgroup", "layernorm.ssbo", "prefix_sum", "elementwise"};

// Every OpCapability of a module, found by walking all its instructions (independent of the
// build step, which reads only the leading run).
std::set<uint32_t> parse_capabilities(const ShaderModuleData& m) {
  std::set<uint32_t> caps;
  for (size_t at = 5; at < m.word_count && (m.words[at] >> 16) > 0; at += m.words[at] >> 16)
    if ((m.words[at] & 0xFFFF) == 17) caps.insert(m.words[at + 1]);
  return caps;
}

std::set<uint32_t> table_capabilities(const char* name) {
  const ShaderModuleData& m = find_shader(name);
  return {m.capabilities, m.capabilities + m.capability_count};
}

constexpr uint32_t kSampledBuffer = 46, kGroupNonUniform = 61, kVote = 62, kArithmetic = 63;

TEST(KernelNeeds, CapabilityTableIsReadFromTheModules) {
  for (const char* name : kVariantModules) EXPECT_EQ(table_capabilities(name), parse_capabilities(find_shader(name))) << name;
  const auto has = [](const char* name, uint32_t cap) { return table_capabilities(name).count(cap) == 1; };
  EXPECT_TRUE(has("knn", kVote) && has("knn", kGroupNonUniform) && has("knn", kSampledBuffer));
  EXPECT_TRUE(has("knn.ssbo", kVote) && !has("knn.ssbo", kSampledBuffer));
  EXPECT_TRUE(!has("knn.nosubgroup", kVote) && !has("knn.nosubgroup", kGroupNonUniform) && has("knn.nosubgroup", kSampledBuffer));
  EXPECT_EQ(table_capabilities("knn.ssbo.nosubgroup"), std::set<uint32_t>{1});  // Shader only
  EXPECT_TRUE(has("preprocess_normal_angles", kArithmetic));
  EXPECT_FALSE(has("preprocess_normal_angles.nosubgroup", kArithmetic));
  EXPECT_TRUE(has("gemm", kSampledBuffer) && !has("gemm.ssbo", kSampledBuffer));
  EXPECT_EQ(spirv_capability_name(kVote), "GroupNonUniformVote");
}

TEST(KernelNeeds, SharedMemoryIsReadFromTheModuleAtTheWorkgroupSize) {
  const auto S = BindingType::Storage;
  auto shared = [](const char* name, std::vector<int32_t> spec) {
    return kernel_needs({name, {}, 0, spec}, find_shader(name)).shared_bytes;
  };
  EXPECT_EQ(shared("prefix_sum", {256}), 256u * 4);                  // int run_total[L]
  EXPECT_EQ(shared("prefix_sum", {100}), 100u * 4);
  EXPECT_EQ(shared("knn_grid_setup", {256, 4}), 2u * 256 * 16);      // 2 vec3[L], vec3 counted as 16 bytes
  EXPECT_EQ(shared("preprocess_normal_angles.nosubgroup", {64}), 2u * 64 * 16);
  EXPECT_EQ(shared("preprocess_normal_angles", {64}), 0u);
  EXPECT_EQ(shared("gemm", {64}), 0u);  // its arrays are per invocation
  const KernelNeeds n = kernel_needs({"gemm.ssbo", {S, S, S, S, S, S, S, S}, 76, {64}}, find_shader("gemm.ssbo"));
  EXPECT_EQ(n.storage_buffers, 8u);
  EXPECT_EQ(n.texel_buffers, 0u);
  EXPECT_EQ(n.workgroup_size, 64u);
}

TEST(KernelVariants, TexelReadsWhereTheyFitElseStorageBuffers) {
  DeviceCaps c;
  c.uniform_texel_formats = true;
  c.max_texel_buffer_elements = 65536;  // PanVK
  const BufferRegion frame{VK_NULL_HANDLE, 0, 480 * 640 * 4}, small{VK_NULL_HANDLE, 0, 65536 * 4};
  EXPECT_EQ(choose_read_path(c, {{small, VK_FORMAT_R32_SFLOAT}}), ReadPath::Texel);
  EXPECT_EQ(choose_read_path(c, {{small, VK_FORMAT_R32_SFLOAT}, {frame, VK_FORMAT_R32_SFLOAT}}), ReadPath::Storage);
  EXPECT_EQ(choose_read_path(c, {{frame, VK_FORMAT_R32G32B32A32_SFLOAT}}), ReadPath::Storage);  // 76,800 texels
  EXPECT_EQ(choose_read_path(c, {{small, VK_FORMAT_R32G32B32A32_SFLOAT}}), ReadPath::Texel);
  c.uniform_texel_formats = false;
  EXPECT_EQ(choose_read_path(c, {{small, VK_FORMAT_R32_SFLOAT}}), ReadPath::Storage);
  EXPECT_EQ(kernel_variant("knn", ReadPath::Storage, false), "knn.ssbo.nosubgroup");
  EXPECT_EQ(kernel_variant("gemm", ReadPath::Texel), "gemm");
  c.subgroup_ops = VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_VOTE_BIT;
  EXPECT_FALSE(has_subgroup_ops(c, VK_SUBGROUP_FEATURE_VOTE_BIT));  // no stage reported
  c.subgroup_stages = VK_SHADER_STAGE_COMPUTE_BIT;
  EXPECT_TRUE(has_subgroup_ops(c, VK_SUBGROUP_FEATURE_VOTE_BIT));
  EXPECT_FALSE(has_subgroup_ops(c, VK_SUBGROUP_FEATURE_ARITHMETIC_BIT));
}

TEST(KernelVariants, OneDimensionalGridsFoldWithinTheDeviceLimits) {
  DeviceCaps c;
  c.max_workgroup_count[0] = 4, c.max_workgroup_count[1] = 3, c.max_workgroup_count[2] = 5;
  for (int64_t groups = 1; groups <= 60; ++groups) {
    const auto g = grid_1d(c, groups * 64 - 63, 64);
    EXPECT_TRUE(g[0] >= 1 && g[0] <= 4 && g[1] >= 1 && g[1] <= 3 && g[2] >= 1 && g[2] <= 5) << groups;
    EXPECT_GE(int64_t(g[0]) * g[1] * g[2], groups);
    EXPECT_LT(int64_t(g[0]) * g[1] * (g[2] - 1), groups) << "a whole z slice of excess groups";
  }
  EXPECT_THROW(grid_1d(c, 61 * 64, 64), Error);
}

TEST_F(VkTest, KernelTheDeviceCannotRunIsRefusedInOneLine) {
  const std::string device = "device '" + ctx().caps().name + "' cannot run kernel ";
  const auto T = BindingType::UniformTexel, S = BindingType::Storage;
  const PipelineDesc knn{"knn", {T, T, S, S, S}, 12, {64, 16, 0, 4}};
  {
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.subgroup_ops = VK_SUBGROUP_FEATURE_BASIC_BIT; });
    EXPECT_EQ(error_of([&] { ctx().pipelines().get(knn); }),
              device + "'knn': needs subgroup vote operations in compute shaders; the device reports basic");
  }
  {
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.subgroup_stages &= ~VK_SHADER_STAGE_COMPUTE_BIT; });
    EXPECT_EQ(error_of([&] { ctx().pipelines().get(knn); }),
              device + "'knn': needs subgroup basic, vote operations in compute shaders; the device reports none");
  }
  {
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.api_version = VK_API_VERSION_1_0; });
    EXPECT_EQ(error_of([&] { ctx().pipelines().get({"prefix_sum", {S, S}, 4, {256}}); }),
              device + "'prefix_sum': needs Vulkan 1.1 (SPIR-V 1.3); the device reports Vulkan 1.0");
  }
  {
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.max_workgroup_size[0] = 128; });
    EXPECT_EQ(error_of([&] { ctx().pipelines().get({"prefix_sum", {S, S}, 4, {256}}); }),
              device + "'prefix_sum': needs 256 invocations per workgroup; the device's maxComputeWorkGroupSize[0] is 128");
  }
  {  // The storage-buffer GEMM binds 8 storage buffers: a device with 4 per stage gets none.
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.max_texel_buffer_elements = 0, c.max_per_stage_storage_buffers = 4; });
    Graph g(ctx(), "small device");
    Tensor a = g.input("a", {DType::F32, {5, 8}}), b = g.input("b", {DType::F32, {8, 4}});
    g.output("c", ops::matmul(g, a, b, {}, {}, "proj"));
    EXPECT_EQ(error_of([&] { g.compile(); }),
              "graph 'small device', matmul 'proj': " + device +
                  "'gemm.ssbo': needs 8 storage buffers; the device's maxPerStageDescriptorStorageBuffers is 4");
  }
  {  // No variant of the grid KNN's bounding box avoids shared memory: refused when compiled.
    ScopedCaps caps(ctx(), [](DeviceCaps& c) { c.max_shared_memory = 4096; });
    Graph g(ctx(), "points");
    Tensor p = g.input("p", {DType::F32, {300, 4}});
    g.output("nei", g.add1(std::make_unique<Knn>(16, Knn::Method::Grid), {p, p}, "neighbours"));
    const std::string e = error_of([&] { g.compile(); });
    EXPECT_EQ(e, "graph 'points', knn 'neighbours': " + device +
                     "'knn_grid_setup': needs 8192 bytes of shared memory; the device's maxComputeSharedMemorySize is 4096");
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  EXPECT_NO_THROW(ctx().pipelines().get(knn));  // the device's own capabilities again
}

TEST_F(VkTest, NarrowedCapabilitiesMayNotExceedTheDevice) {
  DeviceCaps c = ctx().caps();
  c.max_texel_buffer_elements += 1;
  EXPECT_THROW(ctx().narrow_caps(c), Error);
}

// fp32 accumulation error bound of a GEMM (as tests/test_gemm.cpp).
void expect_gemm_close(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& abs_sum,
                       double rel, const std::string& what) {
  ASSERT_EQ(got.size(), want.size());
  size_t bad = 0;
  for (size_t i = 0; i < got.size(); ++i) bad += !(std::abs(got[i] - want[i]) <= rel * abs_sum[i] + 1e-6);
  EXPECT_EQ(bad, 0u) << what;
}

const std::vector<DeviceVariant> kReadAndGridVariants = {storage_reads(), folded_grids()};

TEST_F(VkTest, GemmConvAndWinogradOnEveryReadPath) {
  const int64_t M = 97, N = 61, K = 131, H = 13, W = 17, cin = 8, cout = 12;
  auto a = random_floats(size_t(M * K), 1), b = random_floats(size_t(K * N), 2), bias = random_floats(size_t(N), 3);
  auto x = random_floats(size_t(H * W * cin), 4), w = random_floats(size_t(9 * cin * cout), 5);
  std::vector<double> mm_sum, conv_sum;
  auto mm_want = ref_matmul(a, b, &bias, M, N, K, &mm_sum);
  for (double& v : mm_want) v = ref_gelu(v);
  int64_t oh, ow;
  const auto conv_want = ref_conv2d(x, w, nullptr, H, W, cin, 3, 3, cout, 1, 1, 1, &oh, &ow, &conv_sum);
  // The GEMM's own grid (N tiles, M tiles, batch) is 2-D and not folded (its counts stay far
  // below the limits at the model's sizes, and the recorder refuses beyond): storage reads only.
  for (const DeviceVariant& v : {storage_reads()}) {
    ScopedCaps caps(ctx(), v.narrow);
    Graph g(ctx(), "gemm " + v.name);
    Tensor ta = g.input("a", {DType::F32, {M, K}}), tx = g.input("x", {DType::F32, {H, W, cin}});
    g.output("mm", ops::matmul(g, ta, g.constant("b", {K, N}, b), g.constant("bias", {N}, bias), {Activation::Gelu}));
    g.output("conv", ops::conv2d(g, tx, g.constant("w", {3, 3, cin, cout}, w), {}, ConvParams::same(1, 1)));
    g.output("winograd", ops::conv3x3_winograd(g, tx, w, {}, {}, "winograd"));
    auto prog = g.compile();
    prog->write_input("a", a);
    prog->write_input("x", x);
    prog->run();
    expect_gemm_close(prog->output_f32("mm"), mm_want, mm_sum, 4e-6, "matmul " + v.name);
    expect_gemm_close(prog->output_f32("conv"), conv_want, conv_sum, 4e-6, "conv2d " + v.name);
    expect_gemm_close(prog->output_f32("winograd"), conv_want, conv_sum, 2e-5, "winograd " + v.name);
  }
}

TEST_F(VkTest, NormsAndPointOpsOnEveryReadPathAndGrid) {
  const int64_t rows = 301, k = 5, m = 411;  // relative_position: rows <= points
  for (const DeviceVariant& v : kReadAndGridVariants) {
    ScopedCaps caps(ctx(), v.narrow);
    for (const int64_t c : {37, 96}) {
      const std::string what = v.name + " C=" + std::to_string(c);
      auto x = random_floats(size_t(rows * c), 11), gm = random_floats(size_t(c), 12), bt = random_floats(size_t(c), 13);
      auto s = random_floats(size_t(rows * k * c), 14, -3.f, 3.f), xk = random_floats(size_t(rows * k * c), 15);
      const auto idx = random_indices(size_t(rows * k), int32_t(m), 16);
      auto src = random_floats(size_t(m * c), 17), xyz = random_floats(size_t(m * 3), 18);
      Graph g(ctx(), "norms " + what);
      Tensor tx = g.input("x", {DType::F32, {rows, c}});
      Tensor ti = g.input("idx", {DType::I32, {rows, k}});
      g.output("ln", ops::layer_norm(g, tx, g.constant("g", {c}, gm), g.constant("b", {c}, bt)));
      g.output("sm", ops::softmax(g, tx));
      g.output("pool", ops::softmax_pool(g, g.constant("xk", {rows, k, c}, xk), g.constant("s", {rows, k, c}, s)));
      g.output("gmax", ops::gather_max(g, g.constant("src", {m, c}, src), ti));
      g.output("rel", ops::relative_position(g, g.constant("xyz", {m, 3}, xyz), ti));
      auto prog = g.compile();
      prog->write_input("x", x);
      prog->write_input("idx", idx);
      prog->run();
      expect_near_all(prog->output_f32("ln"), ref_layer_norm(x, gm, bt, rows, c, 1e-5), 1e-5, 1e-5, "layer_norm " + what);
      expect_near_all(prog->output_f32("sm"), ref_softmax(x, rows, c), 1e-7, 1e-5, "softmax " + what);
      expect_near_all(prog->output_f32("pool"), ref_softmax_pool(xk, s, rows, k, c), 1e-6, 1e-5, "softmax_pool " + what);
      expect_near_all(prog->output_f32("gmax"), ref_gather_max(src, c, idx, rows, k), 0, 0, "gather_max " + what);
      expect_near_all(prog->output_f32("rel"), ref_relative_position(xyz, idx, rows, k), 1e-6, 1e-6, "relpos " + what);
    }
  }
}

TEST(KernelVariants, SingleWorkgroupKernelsShrinkToTheDevice) {
  DeviceCaps c;
  c.max_workgroup_invocations = 1024, c.max_workgroup_size[0] = 1024;
  EXPECT_EQ(single_workgroup_size(c, 256), 256);
  c.max_workgroup_invocations = 192;
  EXPECT_EQ(single_workgroup_size(c, 256), 128);
  c.max_workgroup_size[0] = 100;
  EXPECT_EQ(single_workgroup_size(c, 256), 64);
}

TEST_F(VkTest, KnnAndNormalAnglesOnEveryVariant) {
  const std::vector<DeviceVariant> variants = {storage_reads(), no_subgroups(), folded_grids(),
                                               storage_reads_without_subgroups(), small_workgroups()};
  const std::vector<float> s3 = random_floats(517 * 3, 21), s4 = random_floats(1021 * 4, 22), q = random_floats(333 * 4, 23);
  const std::vector<int32_t> want3 = ref_knn_f32(s3, 3, q, 4, 16), want4 = ref_knn_f32(s4, 4, q, 4, 7);
  const int h = 37, w = 53;
  std::vector<float> depth = random_floats(size_t(h * w), 24, 550.f, 700.f);
  for (size_t i = 0; i < depth.size(); i += 7) depth[i] = i % 2 ? 0.f : 2500.f;  // holes and far pixels
  for (float& d : depth) d = std::floor(d);
  const float fx = 572.4114f, fy = 573.57043f;
  const std::vector<float> raw = ref_plane_fit_normals(depth, h, w, fx, fy, 5, 2000, 20, 1.f);
  const std::vector<float> normals = ref_median3(raw, h, w), angles = ref_normal_angles(normals);
  for (const DeviceVariant& v : variants) {
    ScopedCaps caps(ctx(), v.narrow);
    EXPECT_EQ(run_knn(ctx(), s3, 3, q, 4, 16, Knn::Method::BruteForce), want3) << "brute force " << v.name;
    EXPECT_EQ(run_knn(ctx(), s3, 3, q, 4, 16, Knn::Method::Grid), want3) << "grid " << v.name;
    EXPECT_EQ(run_knn(ctx(), s4, 4, q, 4, 7, Knn::Method::Grid), want4) << "grid, 4 columns " << v.name;
    const NormalOutputs out = run_normals(ctx(), depth, h, w, fx, fy, 1.f);
    EXPECT_EQ(out.normals, normals) << "normals " << v.name;
    expect_near_all(out.angles, std::vector<double>(angles.begin(), angles.end()), 4e-5, 0, "angles " + v.name);
    EXPECT_EQ(out.image, ref_angle_image(out.angles)) << "angle image (per-image min-max) " << v.name;
  }
}

}  // namespace
}  // namespace vkpose::test
