// Preprocessing parity with the Python reference on the golden sets (tiny: committed, lm: the
// golden.lm fixture): hole filling and point selection (CPU), normals, angles, the angle image,
// the 9 point channels (back-projection on the CPU, bit-exact) and the KNN / sub / interp indices
// (GPU; identical index tensors, ties broken canonically in both).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "src/io/camera.h"
#include "src/preprocess/depth_fill.h"
#include "src/preprocess/point_selection.h"
#include "models/preprocess/preprocess_graph.h"
#include "models/format/model_weights.h"
#include "models/format/tensor_file.h"
#include "tests/golden.h"
#include "tests/reference_preprocess.h"
#include "tests/test_data.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

struct Golden {
  std::shared_ptr<const TensorFile> file;
  ModelConfig config;
  uint32_t seed = 0;
  std::vector<uint16_t> raw;
  PinholeCamera camera{};  // the float64 intrinsics the reference ran with (camera.json)
  const FileTensor& get(const std::string& n) const { return file->get(n); }
};

Golden load(const std::string& dir) {
  Golden g;
  g.file = TensorFile::open(dir + "/golden.safetensors");
  g.config = parse_model_config(g.file->metadata("vkpose.config"), dir);
  g.seed = uint32_t(std::stoul(g.file->metadata("seed")));
  for (int32_t v : g.get("input.depth_raw").to_i32()) g.raw.push_back(uint16_t(v));
  const CameraIntrinsics k = parse_camera(dir + "/camera.json");
  g.camera = {k.fx, k.fy, k.cx, k.cy};
  return g;
}

// Fraction of the elements that differ, and the largest difference.
struct Diff {
  int64_t differing = 0;
  double max_abs = 0;
};
Diff diff(const std::vector<float>& a, const std::vector<float>& b) {
  Diff d;
  for (size_t i = 0; i < a.size(); ++i) {
    const double e = std::abs(double(a[i]) - double(b[i]));
    d.differing += a[i] != b[i];
    d.max_abs = std::max(d.max_abs, e);
  }
  return d;
}

// [1, C, N] -> the rows [N, C] of a golden index tensor, as int32.
std::vector<int32_t> rows_i32(const FileTensor& t) {
  std::vector<int32_t> v = t.to_i32();
  return v;  // golden [1, N, k] is already row-major [N, k]
}

class PreprocessGolden : public VkTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(PreprocessGolden, HoleFillingIsBitExact) {
  const Golden g = load(GetParam());
  const std::vector<float> filled = fill_depth(g.raw, g.config.img_h, g.config.img_w, g.config);
  const Diff d = diff(filled, g.get("pre.depth_filled").to_f32());
  EXPECT_EQ(d.differing, 0) << "max |Δ| = " << d.max_abs << " mm";
}

TEST_P(PreprocessGolden, PointSelectionReplaysTheSeed) {
  const Golden g = load(GetParam());
  const std::vector<float> filled = g.get("pre.depth_filled").to_f32();
  const std::vector<int32_t> choose = select_points(filled, g.config.n_points, g.seed, g.config.min_valid_points);
  EXPECT_EQ(choose, g.get("pre.choose").to_i32());
  EXPECT_EQ(read_choose_file(GetParam() + "/choose.bin", g.config.n_points, int64_t(g.config.img_h) * g.config.img_w),
            choose);
}

TEST_P(PreprocessGolden, GpuStagesMatchTheReference) {
  const Golden g = load(GetParam());
  const ModelConfig& c = g.config;
  const std::vector<float> filled = g.get("pre.depth_filled").to_f32();
  const std::vector<int32_t> choose = g.get("pre.choose").to_i32();
  const PreprocessResult r = run_preprocess_graph(ctx(), c, filled, g.camera, choose);
  const int64_t pixels = int64_t(c.img_h) * c.img_w;

  // Normals: the integer plane fit is exact; the float tail (sqrt, 1/s, products) is IEEE.
  const Diff dn = diff(r.normals, g.get("pre.normals").to_f32());
  EXPECT_LE(dn.max_abs, 1e-6) << "normals";
  RecordProperty("normals_differing", std::to_string(dn.differing));
  std::printf("[ %s ] normals: %lld of %lld values differ, max |Δ| %.3g\n", c.name.c_str(), (long long)dn.differing,
              (long long)(3 * pixels), dn.max_abs);

  // Angles: acos within 1 ulp of exact vs numpy's SVML arccos (up to 2 ulp): a few ulp of 180°.
  const Diff da = diff(r.angles_deg, g.get("pre.angles_deg").to_f32());
  EXPECT_LE(da.max_abs, 1e-4) << "angles_deg";
  std::printf("[ %s ] angles: %lld differ, max |Δ| %.3g deg\n", c.name.c_str(), (long long)da.differing, da.max_abs);

  // The angle image: codes are truncated, so an ulp can flip one; at most 0.1 % and by 1.
  const std::vector<float> want_img = channels_last(g.get("pre.nrm_angles"));
  const Diff di = diff(r.angle_image, want_img);
  EXPECT_LE(di.differing, 3 * pixels / 1000) << "angle image codes";
  EXPECT_LE(di.max_abs, 1.0) << "angle image codes";
  std::printf("[ %s ] angle image: %lld of %lld codes differ, max %g\n", c.name.c_str(), (long long)di.differing,
              (long long)(3 * pixels), di.max_abs);

  // The 9 point channels: xyz bit-identical to the float64 reference, then the image codes and
  // the normals as above.
  const std::vector<float> want_cld = channels_last(g.get("pre.cld_angle_nrm"));
  ASSERT_EQ(r.cld.size(), want_cld.size());
  std::vector<float> got_xyz, want_xyz, got_rest, want_rest;
  for (size_t i = 0; i < r.cld.size(); ++i) {
    ((i % 9) < 3 ? got_xyz : got_rest).push_back(r.cld[i]);
    ((i % 9) < 3 ? want_xyz : want_rest).push_back(want_cld[i]);
  }
  const Diff dr = diff(got_rest, want_rest);
  EXPECT_EQ(got_xyz, want_xyz) << "cld xyz (m)";
  expect_parity(r.cld, want_cld, 1e-3, "cld_angle_nrm");
  std::printf("[ %s ] cld: xyz identical; codes+normals %lld differ (max %g)\n", c.name.c_str(),
              (long long)dr.differing, dr.max_abs);

  // Levels: xyz prefixes, and the neighbour, sub-sampling and interpolation indices identical to
  // the reference's: the same float32 metric, ties to the lower index (knn.comp, preprocess.knn).
  const std::vector<int64_t> n = point_level_sizes(c);
  for (size_t i = 0; i < r.nei.size(); ++i) {
    const std::string s = std::to_string(i);
    EXPECT_EQ(r.xyz[i], g.get("pre.cld_xyz" + s).to_f32()) << "xyz" << s;
    const std::vector<int32_t> want_nei = rows_i32(g.get("pre.cld_nei_idx" + s));
    int64_t rows = 0;
    for (size_t q = 0; q < want_nei.size() / size_t(c.randla_k); ++q)
      rows += !std::equal(want_nei.begin() + q * c.randla_k, want_nei.begin() + (q + 1) * c.randla_k,
                          r.nei[i].begin() + q * c.randla_k);
    EXPECT_EQ(rows, 0) << "nei" << s << ": rows that differ from the reference";
    if (rows) expect_knn_equivalent(r.nei[i], want_nei, r.xyz[i], r.xyz[i], c.randla_k, 0.0, "nei" + s);  // which
    const std::vector<int32_t> head(r.nei[i].begin(), r.nei[i].begin() + n[i + 1] * c.randla_k);
    EXPECT_EQ(r.sub[i], head) << "sub" << s;
    EXPECT_EQ(r.sub[i], rows_i32(g.get("pre.cld_sub_idx" + s))) << "sub" << s;
    EXPECT_EQ(r.interp[i], rows_i32(g.get("pre.cld_interp_idx" + s))) << "interp" << s;
    std::printf("[ %s ] level %zu: %lld of %lld neighbour rows differ\n", c.name.c_str(), i, (long long)rows,
                (long long)n[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Golden, PreprocessGolden,
                         ::testing::Values(test_data_dir() + "/tiny", golden_lm_dir()),
                         [](const auto& info) { return info.index == 0 ? std::string("tiny") : std::string("lm"); });

}  // namespace
}  // namespace vkpose::test
