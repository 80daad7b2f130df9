// The preprocessing kernels against the plain C++ references on random inputs of odd sizes,
// and the CPU point selection's wrap padding and rejection.
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "core/error.h"
#include "engine/graph.h"
#include "src/preprocess/point_selection.h"
#include "models/preprocess/preprocess_graph.h"
#include "models/preprocess/preprocess_ops.h"
#include "tests/normals_graph.h"
#include "tests/reference_preprocess.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

// A tilted plane with noise, holes, steps and far pixels: every branch of the plane fit.
std::vector<float> random_depth(int h, int w, uint32_t seed, float unit) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<float> d(size_t(h) * w);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float mm = 600.f + 2.5f * x + 1.5f * y + 8.f * u(rng) + (x > w / 2 ? 40.f : 0.f);
      const float r = u(rng);
      if (r < 0.05f) mm = 0.f;
      else if (r < 0.08f) mm = 2100.f + 100.f * u(rng);
      d[size_t(y) * w + x] = unit == 1.f ? std::floor(mm) : mm * unit;
    }
  return d;
}

TEST_F(VkTest, NormalsAnglesAndAngleImageMatchReference) {
  struct Case { int h, w; float raw_per_mm; } cases[] = {{37, 53, 1.f}, {64, 61, 10.f}, {12, 13, 1.f}, {11, 200, 1.f}};
  for (const Case& c : cases) {
    const std::vector<float> depth = random_depth(c.h, c.w, uint32_t(c.h * c.w), c.raw_per_mm);
    const float fx = 572.4114f, fy = 573.57043f;
    const NormalOutputs out = run_normals(ctx(), depth, c.h, c.w, fx, fy, c.raw_per_mm);
    const std::string what = std::to_string(c.h) + "x" + std::to_string(c.w);
    const std::vector<float> want_raw = ref_plane_fit_normals(depth, c.h, c.w, fx, fy, 5, 2000, 20, c.raw_per_mm);
    const std::vector<float>& got_raw4 = out.raw;
    std::vector<float> got_raw;
    for (size_t i = 0; i < got_raw4.size(); ++i)
      if (i % 4 != 3) got_raw.push_back(got_raw4[i]);
    // The plane fit is integer-exact up to one GLSL sqrt: Vulkan allows sqrt 2 ulp (inversesqrt)
    // + 2.5 ulp (the reciprocal), so with the correctly rounded scaling each component is within
    // 6 ulp of the reference, relative to its own size (holes stay exactly 0).
    constexpr double kSqrtRtol = 6.0 / (1 << 24);
    const auto as_double = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
    expect_near_all(got_raw, as_double(want_raw), 0, kSqrtRtol, "plane fit " + what);
    // The median only compares: exact on the kernel's own plane fit, within the sqrt's tolerance
    // of the reference's.
    const std::vector<float>& normals = out.normals;
    EXPECT_EQ(normals, ref_median3(got_raw, c.h, c.w)) << "median " << what;
    expect_near_all(normals, as_double(ref_median3(want_raw, c.h, c.w)), 0, kSqrtRtol, "median " + what);
    // musl's acosf with exact operations but two GLSL sqrt (4.5 ulp each, above): at most
    // 2 x 4.5 ulp of s <= 1 rad-scaled to degrees (3.1e-5) + 1 ulp of 180 for the reference's
    // rounding (1.5e-5).
    const std::vector<float>& angles = out.angles;
    const std::vector<float> want_angles = ref_normal_angles(normals);
    expect_near_all(angles, as_double(want_angles), 5e-5, 0, "angles " + what);
    EXPECT_EQ(out.image, ref_angle_image(angles)) << "angle image " << what;
  }
}

TEST_F(VkTest, AngleImageGuardsConstantAndEmptyChannels) {
  // Channel 0 constant, channel 1 without any valid pixel, channel 2 with a value above 255.
  const std::vector<float> angles = {30, 360, 10, 30, 360, 200, 30, 360, 420, 30, 360, 360, 30, 360, 90};
  Graph g(ctx(), "angle_image");
  const Tensor a = g.input("angles", {DType::F32, {1, 5, 3}});
  // The range comes from NormalAngles in the model; here from a tiny host-side encoding.
  std::vector<uint32_t> range(6, 0);
  auto bits = [](float f) { uint32_t u; std::memcpy(&u, &f, 4); return u; };
  range[0] = bits(30.f), range[3] = 0x7F800000u - bits(30.f);
  range[2] = bits(200.f), range[5] = 0x7F800000u - bits(10.f);
  const Tensor r = g.constant("range", {DType::U32, {6}}, range.data());
  const auto out = g.add(std::make_unique<AngleImage>(), {a, r});
  g.output("image", out[0]);
  auto prog = g.compile();
  prog->write_input("angles", angles);
  prog->run();
  EXPECT_EQ(prog->output_f32("image"), ref_angle_image(angles));
  EXPECT_EQ(prog->output_f32("image"),
            (std::vector<float>{0, 255, 0, 0, 255, 253, 0, 255, 164, 0, 255, 255, 0, 255, 106}));  // = the reference's scale_pseudo
}

TEST_F(VkTest, GatherPointsMatchesReference) {
  const int h = 29, w = 43, n = 301;
  const std::vector<float> xyz = random_floats(size_t(n * 3), 5, -2.f, 2.f);
  const std::vector<float> image = random_floats(size_t(h * w * 3), 6, 0.f, 255.f),
                           normals = random_floats(size_t(h * w * 3), 7);
  std::vector<int32_t> choose(n);
  std::mt19937 rng(8);
  for (int32_t& c : choose) c = int32_t(rng() % uint32_t(h * w));
  Graph g(ctx(), "gather");
  const Tensor tx = g.input("xyz", {DType::F32, {n, 3}});
  const Tensor ti = g.input("image", {DType::F32, {h, w, 3}}), tn = g.input("normals", {DType::F32, {h, w, 3}});
  const Tensor ch = g.input("choose", {DType::I32, {n}});
  const auto out = g.add(std::make_unique<GatherPoints>(), {tx, ti, tn, ch});
  g.output("cld", out[0]);
  g.output("xyz", out[1]);
  g.output("xyz4", out[2]);
  auto prog = g.compile();
  prog->write_input("xyz", xyz);
  prog->write_input("image", image);
  prog->write_input("normals", normals);
  prog->write_input("choose", choose);
  prog->run();
  EXPECT_EQ(prog->output_f32("cld"), ref_gather_points(xyz, image, normals, choose));
  EXPECT_EQ(prog->output_f32("xyz"), xyz);
  const std::vector<float> xyz4 = prog->output_f32("xyz4");
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c) ASSERT_EQ(xyz4[size_t(i) * 4 + c], c < 3 ? xyz[size_t(i) * 3 + c] : 0.f) << i;
}

TEST(BackProjection, IsTheFloat64FormulaCastToFloat32) {
  // Pixels where float32 arithmetic with float32 camera values rounds differently (near the
  // principal point, far depth): the host computes in float64 as the official dpt_2_pcld.
  const int w = 640;
  const PinholeCamera k{572.4114, 573.57043, 325.2611, 242.04899};
  std::vector<float> depth(size_t(w) * 480, 0.f);
  std::vector<int32_t> choose;
  std::mt19937 rng(3);
  for (int i = 0; i < 4000; ++i) {
    const int32_t pix = int32_t(rng() % depth.size());
    depth[size_t(pix)] = float(1 + rng() % 65535);
    choose.push_back(pix);
  }
  choose.push_back(0);  // no depth: (0, 0, 0)
  depth[0] = 0.f;
  const std::vector<float> xyz = back_project(depth, w, k, 1000.0, choose);
  int64_t differs_from_float32_math = 0;
  for (size_t i = 0; i < choose.size(); ++i) {
    const int u = choose[i] % w, v = choose[i] / w;
    const float z = depth[size_t(choose[i])] / 1000.f;
    const double x = (double(u) - k.cx) * double(z) / k.fx, y = (double(v) - k.cy) * double(z) / k.fy;
    ASSERT_EQ(xyz[i * 3 + 0], z > 0 ? float(x) : 0.f) << i;
    ASSERT_EQ(xyz[i * 3 + 1], z > 0 ? float(y) : 0.f) << i;
    ASSERT_EQ(xyz[i * 3 + 2], z) << i;
    differs_from_float32_math += z > 0 && (float(u) - float(k.cx)) * z / float(k.fx) != float(x);
  }
  EXPECT_GT(differs_from_float32_math, 0) << "the test should include pixels where float32 math is off";
}

TEST(PointSelection, WrapPadsFewValidPixelsAndRejectsBelowTheMinimum) {
  std::vector<float> depth(2000, 0.f);
  for (int i = 0; i < 2000; i += 4) depth[size_t(i)] = 700.f;  // 500 valid pixels
  const std::vector<int32_t> c = select_points(depth, 1024, 3);
  std::map<int32_t, int> count;
  for (int32_t p : c) ++count[p];
  ASSERT_EQ(count.size(), 500u);  // every valid pixel, the first 24 three times (0, 1, 2, ... wrap)
  for (const auto& [p, k] : count) EXPECT_EQ(k, p / 4 < 24 ? 3 : 2) << "pixel " << p;
  EXPECT_EQ(select_points(depth, 1024, 3), c);  // deterministic
  EXPECT_NE(select_points(depth, 1024, 4), c);
  EXPECT_THROW(select_points(depth, 1024, 3, 501), Error);
  std::vector<float> few(1000, 0.f);
  for (int i = 0; i < 399; ++i) few[size_t(i)] = 1.f;
  EXPECT_THROW(select_points(few, 1024, 0), Error);
}

TEST_F(VkTest, AddPreprocessingRejectsWrongInputs) {
  ModelConfig c;
  c.img_h = 12, c.img_w = 16, c.n_points = 64, c.randla_sub_ratio = {4, 4};
  Graph g(ctx(), "bad");
  PreprocessInputs in = add_preprocessing_inputs(g, c);
  PreprocessInputs bad_depth = in, bad_choose = in, bad_xyz = in;
  bad_depth.depth = g.input("depth2", {DType::F32, {12, 15}});
  EXPECT_THROW(add_preprocessing(g, c, bad_depth), Error);
  bad_choose.choose = g.input("choose2", {DType::F32, {64}});
  EXPECT_THROW(add_preprocessing(g, c, bad_choose), Error);
  bad_xyz.xyz = g.input("xyz2", {DType::F32, {64, 4}});
  EXPECT_THROW(add_preprocessing(g, c, bad_xyz), Error);
  c.image_modality = "rgb";  // a colour model without the colour input
  EXPECT_THROW(add_preprocessing(g, c, in), Error);
}

}  // namespace
}  // namespace vkpose::test
