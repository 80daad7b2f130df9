#include "models/randla_net.h"

#include "core/error.h"
#include "engine/ops/gather.h"
#include "engine/ops/ops.h"
#include "engine/ops/relative_position.h"
#include "engine/ops/softmax_pool.h"
#include "models/folded_conv.h"
#include "models/weight_tensors.h"

namespace vkpose {
namespace {

struct Block {
  Graph& g;
  const ModelWeights& w;
  Epilogue lrelu;

  Tensor conv(Tensor x, const std::string& prefix, bool act = true) {
    return add_folded_conv(g, w, x, prefix + ".conv", act ? lrelu : Epilogue{});
  }

  // Att_pooling: scores = x fc (no bias), softmax over the K neighbours per channel, the
  // weighted sum of x, then the folded conv. x [N, K, d_in] -> [N, d_out].
  Tensor attentive_pooling(Tensor x, const std::string& p) {
    Tensor scores = ops::matmul(g, x, WeightTensors(g, w)(p + ".fc.weight"), {}, {}, p + ".fc");
    return conv(ops::softmax_pool(g, x, scores, p + ".pool"), p + ".mlp");
  }

  // Building_block (LFA): f [N, d/2] -> [N, d].
  Tensor local_feature_aggregation(Tensor f, const PointLevel& lv, const std::string& p) {
    // The encoding holds absolute coordinates (~1 m, where fp16 resolves 0.5 mm): f32 in any
    // float storage.
    Tensor enc;  // [N, K, 10]
    {
      const FloatStorageScope f32(g, DType::F32);
      enc = ops::relative_position(g, lv.xyz, lv.nei, p + ".relative_position");
    }
    Tensor geo = conv(enc, p + ".mlp1");                                                // [N, K, d/2]
    // The neighbours' features first, then the encoding (official order).
    Tensor a1 = attentive_pooling(ops::concat(g, {{f, lv.nei}, {geo}}, p + ".cat1"), p + ".att_pooling_1");
    Tensor geo2 = conv(geo, p + ".mlp2");
    return attentive_pooling(ops::concat(g, {{a1, lv.nei}, {geo2}}, p + ".cat2"), p + ".att_pooling_2");
  }

  // Dilated_res_block: LeakyReLU(mlp2(lfa(mlp1(f))) + shortcut(f)). mlp2 and shortcut have no
  // activation, so both run as one GEMM: [lfa, f] [W_mlp2; W_shortcut] + (b_mlp2 + b_shortcut).
  Tensor dilated_residual_block(Tensor f, const PointLevel& lv, const std::string& p) {
    Tensor lfa = local_feature_aggregation(conv(f, p + ".mlp1"), lv, p + ".lfa");
    const FileTensor& w2 = w.tensor(p + ".mlp2.conv.weight");
    const FileTensor& ws = w.tensor(p + ".shortcut.conv.weight");
    std::vector<float> stacked = w.f32(p + ".mlp2.conv.weight"), bias = w.f32(p + ".mlp2.conv.bias");
    const std::vector<float> sw = w.f32(p + ".shortcut.conv.weight"), sb = w.f32(p + ".shortcut.conv.bias");
    stacked.insert(stacked.end(), sw.begin(), sw.end());
    for (size_t i = 0; i < bias.size(); ++i) bias[i] += sb[i];
    Tensor wt = weight_constant(g, p + ".mlp2+shortcut.weight", {w2.shape[0] + ws.shape[0], w2.shape[1]}, stacked);
    Tensor bt = g.constant(p + ".mlp2+shortcut.bias", {int64_t(bias.size())}, bias);
    return ops::matmul(g, ops::concat(g, {{lfa}, {f}}, p + ".cat_shortcut"), wt, bt, lrelu, p + ".mlp2+shortcut");
  }
};

[[noreturn]] void level_error(size_t i, const std::string& what, const TensorDesc& got) {
  throw Error("add_randla_net: level " + std::to_string(i) + ": " + what + " (got " + got.str() + ")");
}

void check_levels(Graph& g, const ModelConfig& c, Tensor cld, const std::vector<PointLevel>& levels) {
  const TensorDesc& cd = g.desc(cld);
  if (cd.dtype != DType::F32 || cd.rank() != 2 || cd.dim(1) != c.randla_in_c)
    throw Error("add_randla_net: cld must be f32 [N, " + std::to_string(c.randla_in_c) + "] (got " + cd.str() + ")");
  if (levels.size() != c.randla_d_out.size())
    throw Error("add_randla_net: " + std::to_string(levels.size()) + " point levels given, the model has " +
                std::to_string(c.randla_d_out.size()));
  int64_t n = cd.dim(0);
  for (size_t i = 0; i < levels.size(); ++i) {
    const PointLevel& lv = levels[i];
    const int64_t next = i + 1 < levels.size() ? g.desc(levels[i + 1].xyz).dim(0) : g.desc(lv.sub).dim(0);
    const auto expect = [&](Tensor t, const char* name, DType dt, Shape shape) {
      if (!t.valid()) throw Error("add_randla_net: level " + std::to_string(i) + ": " + name + " is missing");
      const TensorDesc& d = g.desc(t);
      if (d.dtype != dt || d.shape != shape)
        level_error(i, std::string(name) + " must be " + TensorDesc{dt, shape}.str(), d);
    };
    expect(lv.xyz, "xyz", DType::F32, {n, 3});
    expect(lv.nei, "nei", DType::I32, {n, c.randla_k});
    expect(lv.sub, "sub", DType::I32, {next, c.randla_k});
    expect(lv.interp, "interp", DType::I32, {n, 1});
    n = next;
  }
}

}  // namespace

RandlaTensors add_randla_net(Graph& g, const ModelWeights& w, Tensor cld, const std::vector<PointLevel>& levels) {
  const ModelConfig& c = w.config();
  check_levels(g, c, cld, levels);
  Block b{g, w, {Activation::LeakyRelu, c.randla_leaky_slope}};
  const size_t nl = levels.size();
  RandlaTensors t;

  const auto randla = g.scope("randla");
  {
    const auto scope = g.scope("fc0");
    t.fc0 = b.conv(cld, "rndla_pre_stages");
  }

  // Encoder; skips = [enc0, pool0, pool1, ..., pool_{L-1}].
  std::vector<Tensor> skips;
  Tensor p = t.fc0;
  for (size_t i = 0; i < nl; ++i) {
    const auto scope = g.scope("enc" + std::to_string(i));
    const std::string name = "rndla_ds_stages." + std::to_string(i);
    t.enc.push_back(b.dilated_residual_block(p, levels[i], name));
    p = ops::gather_max(g, t.enc.back(), levels[i].sub, name + ".pool");
    t.pool.push_back(p);
    if (i == 0) skips.push_back(t.enc[0]);
    skips.push_back(p);
  }

  // Decoder j: nearest interpolation from level L-j to level L-1-j, [skip, interpolated], conv.
  for (size_t j = 0; j < nl; ++j) {
    const auto scope = g.scope("dec" + std::to_string(j));
    const std::string name = "rndla_up_stages." + std::to_string(j);
    const Tensor skip = skips[skips.size() - j - 2];
    p = b.conv(ops::concat(g, {{skip}, {p, levels[nl - 1 - j].interp}}, name + ".cat"), name);
    t.dec.push_back(p);
  }
  return t;
}

}  // namespace vkpose
