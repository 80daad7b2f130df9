// Fused features and the three heads against the PyTorch reference (golden data), on the tiny
// and LineMod sets: the fusion from the golden image and point features, the heads from the
// golden fused features, and the whole point path (RandLA-Net -> fusion -> heads) end to end.
// Tolerance: max-abs error <= 1e-3 x RMS (fp32).
#include <cstring>

#include "core/error.h"
#include "models/heads.h"
#include "models/randla_net.h"
#include "models/format/tensor_file.h"
#include "tests/reference_points.h"
#include "tests/device_variants.h"
#include "tests/test_data.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

constexpr double kTolerance = 1e-3;

std::vector<double> golden_features(const TensorFile& gold, const std::string& name) {
  const FileTensor& t = gold.get(name);
  const int64_t c = t.shape.at(1);
  return channels_last(t.to_f32(), c, t.numel() / c);
}

std::vector<float> as_f32(const std::vector<double>& d) { return std::vector<float>(d.begin(), d.end()); }

// pred_kp_ofs [1, n_kps, N, 3] as [N, n_kps * 3] with column k * 3 + xyz.
std::vector<double> golden_keypoint_offsets(const TensorFile& gold) {
  const FileTensor& t = gold.get("net.head.pred_kp_ofs");
  const int64_t kps = t.shape.at(1), n = t.shape.at(2);
  const std::vector<float> v = t.to_f32();
  std::vector<double> out(v.size());
  for (int64_t k = 0; k < kps; ++k)
    for (int64_t i = 0; i < n; ++i)
      for (int j = 0; j < 3; ++j) out[(i * kps + k) * 3 + j] = v[(k * n + i) * 3 + j];
  return out;
}

void expect_heads(Program& prog, const TensorFile& gold) {
  expect_rms_close(prog.output_f32("seg"), golden_features(gold, "net.head.pred_rgbd_segs"), kTolerance, "pred_rgbd_segs");
  const std::vector<float> ctr = gold.get("net.head.pred_ctr_ofs").to_f32();
  expect_rms_close(prog.output_f32("ctr"), std::vector<double>(ctr.begin(), ctr.end()), kTolerance, "pred_ctr_ofs");
  expect_rms_close(prog.output_f32("kp"), golden_keypoint_offsets(gold), kTolerance, "pred_kp_ofs");
}

void output_heads(Graph& g, const HeadTensors& h) {
  g.output("seg", h.seg);
  g.output("ctr", h.ctr);
  g.output("kp", h.kp);
}

class HeadsParity : public VkTest, public ::testing::WithParamInterface<std::string> {
 protected:
  void SetUp() override {
    VkTest::SetUp();
    w = std::make_unique<ModelWeights>(ModelWeights::load(GetParam() + "/model.vkpw"));
    gold = TensorFile::open(GetParam() + "/golden.safetensors");
    n = gold->get("pre.cld_angle_nrm").shape.at(2);
  }
  void expect_point_path();
  std::unique_ptr<ModelWeights> w;
  std::shared_ptr<const TensorFile> gold;
  int64_t n = 0;
};

TEST_P(HeadsParity, FusedFeaturesMatchTheReference) {
  const ModelConfig& c = w->config();
  Graph g(ctx(), "fusion parity");
  Tensor img = g.input("img", {DType::F32, {n, c.uper_channels}});
  Tensor pts = g.input("pts", {DType::F32, {n, c.point_feature_dim()}});
  g.output("fused", add_fused_features(g, *w, img, pts));
  auto prog = g.compile();
  prog->write_input("img", as_f32(golden_features(*gold, "net.img.nrm_emb_c")));
  prog->write_input("pts", as_f32(golden_features(*gold, "net.rndla.dec3")));
  prog->run();
  // A concatenation moves values: exact.
  expect_rms_close(prog->output_f32("fused"), golden_features(*gold, "net.fuse.rgbd_emb"), 0.0, "fuse.rgbd_emb");
}

TEST_P(HeadsParity, HeadsMatchTheReference) {
  Graph g(ctx(), "heads parity");
  Tensor fused = g.input("fused", {DType::F32, {n, w->config().fused_dim()}});
  output_heads(g, add_heads(g, *w, fused));
  auto prog = g.compile();
  prog->write_input("fused", as_f32(golden_features(*gold, "net.fuse.rgbd_emb")));
  prog->run();
  std::printf("%s, heads from the golden fused features:\n", GetParam().c_str());
  expect_heads(*prog, *gold);
}

// From the point channels and indices to the head outputs, with the image part from the golden.
void HeadsParity::expect_point_path() {
  const ModelConfig& c = w->config();
  Graph g(ctx(), "point path parity");
  Tensor cld = g.input("cld", {DType::F32, {n, c.randla_in_c}});
  std::vector<PointLevel> levels;
  std::vector<std::string> names;
  for (size_t i = 0; i < c.randla_d_out.size(); ++i) {
    PointLevel lv;
    Tensor* slots[] = {&lv.xyz, &lv.nei, &lv.sub, &lv.interp};
    const char* bases[] = {"pre.cld_xyz", "pre.cld_nei_idx", "pre.cld_sub_idx", "pre.cld_interp_idx"};
    for (int s = 0; s < 4; ++s) {
      const std::string name = bases[s] + std::to_string(i);
      const FileTensor& t = gold->get(name);
      *slots[s] = g.input(name, {s == 0 ? DType::F32 : DType::I32, Shape(t.shape.begin() + 1, t.shape.end())});
      names.push_back(name);
    }
    levels.push_back(lv);
  }
  Tensor img = g.input("img", {DType::F32, {n, c.uper_channels}});
  Tensor fused = add_fused_features(g, *w, img, add_randla_net(g, *w, cld, levels).features());
  g.output("fused", fused);
  output_heads(g, add_heads(g, *w, fused));
  auto prog = g.compile();
  prog->write_input("cld", as_f32(golden_features(*gold, "pre.cld_angle_nrm")));
  for (const std::string& name : names) {
    const FileTensor& t = gold->get(name);
    if (t.dtype == FileDType::F32) prog->write_input(name, t.to_f32());
    else prog->write_input(name, t.to_i32());
  }
  prog->write_input("img", as_f32(golden_features(*gold, "net.img.nrm_emb_c")));
  prog->run();
  std::printf("%s, end to end from the point channels:\n", GetParam().c_str());
  expect_rms_close(prog->output_f32("fused"), golden_features(*gold, "net.fuse.rgbd_emb"), kTolerance, "fuse.rgbd_emb");
  expect_heads(*prog, *gold);
}

TEST_P(HeadsParity, PointPathEndToEndMatchesTheReference) { expect_point_path(); }

// The same on a device without texel-buffer reads or subgroup operations (tests/device_variants.h;
// on the tiny set only, to keep it cheap).
TEST_P(HeadsParity, PointPathOnStorageBufferReadsWithoutSubgroups) {
  if (GetParam() != test_data_dir() + "/tiny") GTEST_SKIP() << "run on the tiny set";
  ScopedCaps caps(ctx(), storage_reads_without_subgroups().narrow);
  expect_point_path();
}

INSTANTIATE_TEST_SUITE_P(Golden, HeadsParity,
                         ::testing::Values(test_data_dir() + "/tiny", golden_lm_dir()),
                         [](const auto& info) { return info.index == 0 ? std::string("tiny") : std::string("lm"); });

TEST_F(VkTest, HeadsRejectFeaturesOfTheWrongWidth) {
  const ModelWeights w = ModelWeights::load(test_data_dir() + "/tiny/model.vkpw");
  Graph g(ctx(), "bad heads");
  const int64_t fused_dim = w.config().fused_dim();
  try {
    add_heads(g, w, g.input("fused", {DType::F32, {100, fused_dim + 1}}));
    ADD_FAILURE() << "wrong width accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::strstr(e.what(), "add_heads: fused"), nullptr) << e.what();
  }
  Tensor img = g.input("img", {DType::F32, {100, w.config().uper_channels}});
  EXPECT_THROW(add_fused_features(g, w, img, g.input("pts", {DType::F32, {99, w.config().point_feature_dim()}})), Error);
}

}  // namespace
}  // namespace vkpose::test
