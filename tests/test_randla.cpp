// RandLA-Net parity against the PyTorch reference (golden data): every level (fc0, enc0..3,
// pool0..3, dec0..3) on the committed tiny set and the full LineMod set, fed with the golden
// point channels and neighbourhood indices. Tolerance: max-abs error <= 1e-3 x RMS (fp32).
#include <cstring>

#include "core/error.h"
#include "models/randla_net.h"
#include "models/format/tensor_file.h"
#include "tests/reference_points.h"
#include "tests/test_data.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

constexpr double kTolerance = 1e-3;

struct GoldenLevels {
  std::vector<PointLevel> levels;
  std::vector<std::pair<std::string, const FileTensor*>> uploads;  // graph input name -> golden
};

// The golden pre.cld_* tensors as graph inputs.
GoldenLevels level_inputs(Graph& g, const TensorFile& gold, size_t n) {
  GoldenLevels out;
  for (size_t i = 0; i < n; ++i) {
    PointLevel lv;
    const auto add = [&](const std::string& base, DType dt) {
      const std::string name = base + std::to_string(i);
      const FileTensor& t = gold.get(name);
      out.uploads.push_back({name, &t});
      return g.input(name, {dt, Shape(t.shape.begin() + 1, t.shape.end())});
    };
    lv.xyz = add("pre.cld_xyz", DType::F32);
    lv.nei = add("pre.cld_nei_idx", DType::I32);
    lv.sub = add("pre.cld_sub_idx", DType::I32);
    lv.interp = add("pre.cld_interp_idx", DType::I32);
    out.levels.push_back(lv);
  }
  return out;
}

void upload(Program& prog, const GoldenLevels& lv) {
  for (const auto& [name, t] : lv.uploads) {
    if (t->dtype == FileDType::F32) prog.write_input(name, t->to_f32());
    else prog.write_input(name, t->to_i32());
  }
}

// [1, C, N(, 1)] golden feature map as the engine's [N, C].
std::vector<double> golden_features(const TensorFile& gold, const std::string& name) {
  const FileTensor& t = gold.get(name);
  const int64_t c = t.shape.at(1);
  return channels_last(t.to_f32(), c, t.numel() / c);
}

std::vector<float> golden_cld(const TensorFile& gold) {
  std::vector<double> d = golden_features(gold, "pre.cld_angle_nrm");
  return std::vector<float>(d.begin(), d.end());
}

class RandlaParity : public VkTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(RandlaParity, EveryLevelMatchesTheReference) {
  const std::string dir = GetParam();
  const ModelWeights w = ModelWeights::load(dir + "/model.vkpw");
  auto gold = TensorFile::open(dir + "/golden.safetensors");
  const size_t nl = w.config().randla_d_out.size();
  const int64_t n = gold->get("pre.cld_angle_nrm").shape.at(2);

  Graph g(ctx(), "randla parity");
  Tensor cld = g.input("cld", {DType::F32, {n, w.config().randla_in_c}});
  GoldenLevels lv = level_inputs(g, *gold, nl);
  RandlaTensors t = add_randla_net(g, w, cld, lv.levels);
  std::vector<std::pair<std::string, Tensor>> stages = {{"net.rndla.fc0", t.fc0}};
  for (size_t i = 0; i < nl; ++i) {
    stages.push_back({"net.rndla.enc" + std::to_string(i), t.enc[i]});
    stages.push_back({"net.rndla.pool" + std::to_string(i), t.pool[i]});
    stages.push_back({"net.rndla.dec" + std::to_string(i), t.dec[i]});
  }
  for (const auto& [name, tensor] : stages) g.output(name, tensor);
  auto prog = g.compile();
  prog->write_input("cld", golden_cld(*gold));
  upload(*prog, lv);
  prog->run();
  std::printf("%s:\n", dir.c_str());
  for (const auto& [name, tensor] : stages)
    expect_rms_close(prog->output_f32(name), golden_features(*gold, name), kTolerance, name);
}

INSTANTIATE_TEST_SUITE_P(Golden, RandlaParity,
                         ::testing::Values(test_data_dir() + "/tiny", golden_lm_dir()),
                         [](const auto& info) { return info.index == 0 ? std::string("tiny") : std::string("lm"); });

TEST_F(VkTest, RandlaRejectsLevelsThatDoNotFit) {
  const ModelWeights w = ModelWeights::load(test_data_dir() + "/tiny/model.vkpw");
  auto gold = TensorFile::open(test_data_dir() + "/tiny/golden.safetensors");
  const int64_t n = gold->get("pre.cld_angle_nrm").shape.at(2);
  Graph g(ctx(), "bad randla");
  Tensor cld = g.input("cld", {DType::F32, {n, 9}});
  GoldenLevels lv = level_inputs(g, *gold, 4);

  std::vector<PointLevel> three(lv.levels.begin(), lv.levels.begin() + 3);
  EXPECT_THROW(add_randla_net(g, w, cld, three), Error);
  EXPECT_THROW(add_randla_net(g, w, g.input("cld8", {DType::F32, {n, 8}}), lv.levels), Error);

  std::vector<PointLevel> swapped = lv.levels;
  std::swap(swapped[2].nei, swapped[2].sub);
  try {
    add_randla_net(g, w, cld, swapped);
    ADD_FAILURE() << "swapped nei/sub accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::strstr(e.what(), "level 2: nei"), nullptr) << e.what();
  }
}

}  // namespace
}  // namespace vkpose::test
