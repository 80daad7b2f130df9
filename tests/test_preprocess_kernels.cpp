// The preprocessing kernels against the plain C++ references on random inputs of odd sizes,
// and the CPU point selection's wrap padding and rejection.
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "engine/error.h"
#include "engine/graph.h"
#include "src/preprocess/point_selection.h"
#include "src/preprocess/preprocess_graph.h"
#include "src/preprocess/preprocess_ops.h"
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
    EXPECT_EQ(got_raw, want_raw) << "plane fit " << what;
    const std::vector<float>& normals = out.normals;
    EXPECT_EQ(normals, ref_median3(want_raw, c.h, c.w)) << "median " << what;
    const std::vector<float>& angles = out.angles;
    const std::vector<float> want_angles = ref_normal_angles(normals);
    std::vector<double> wa(want_angles.begin(), want_angles.end());
    expect_near_all(angles, wa, 4e-5, 0, "angles " + what);  // acosf vs musl's: ~2 ulp of 180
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
  const std::vector<float> depth = random_depth(h, w, 5, 1.f);
  const std::vector<float> image = random_floats(size_t(h * w * 3), 6, 0.f, 255.f),
                           normals = random_floats(size_t(h * w * 3), 7);
  std::vector<int32_t> choose(n);
  std::mt19937 rng(8);
  for (int32_t& c : choose) c = int32_t(rng() % uint32_t(h * w));
  const float cam[4] = {572.4114f, 573.57043f, 21.3f, 14.9f};
  Graph g(ctx(), "gather");
  const Tensor d = g.input("depth", {DType::F32, {h, w}}), tc = g.input("camera", {DType::F32, {4}});
  const Tensor ti = g.input("image", {DType::F32, {h, w, 3}}), tn = g.input("normals", {DType::F32, {h, w, 3}});
  const Tensor ch = g.input("choose", {DType::I32, {n}});
  const auto out = g.add(std::make_unique<GatherPoints>(1000.f), {d, tc, ti, tn, ch});
  g.output("cld", out[0]);
  g.output("xyz", out[1]);
  g.output("xyz4", out[2]);
  auto prog = g.compile();
  prog->write_input("depth", depth);
  prog->write_input("camera", cam, 16);
  prog->write_input("image", image);
  prog->write_input("normals", normals);
  prog->write_input("choose", choose);
  prog->run();
  const std::vector<float> want = ref_gather_points(depth, h, w, cam, 1000.f, image, normals, choose);
  EXPECT_EQ(prog->output_f32("cld"), want);
  const std::vector<float> xyz = prog->output_f32("xyz"), xyz4 = prog->output_f32("xyz4");
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c) {
      if (c < 3) ASSERT_EQ(xyz[size_t(i) * 3 + c], want[size_t(i) * 9 + c]) << i;
      ASSERT_EQ(xyz4[size_t(i) * 4 + c], c < 3 ? want[size_t(i) * 9 + c] : 0.f) << i;
    }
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
  const Tensor d = g.input("depth", {DType::F32, {12, 15}}), cam = g.input("camera", {DType::F32, {4}});
  const Tensor ch = g.input("choose", {DType::I32, {64}});
  EXPECT_THROW(add_preprocessing(g, c, d, cam, ch), Error);
  const Tensor d2 = g.input("depth2", {DType::F32, {12, 16}}), ch2 = g.input("choose2", {DType::F32, {64}});
  EXPECT_THROW(add_preprocessing(g, c, d2, cam, ch2), Error);
}

}  // namespace
}  // namespace vkpose::test
