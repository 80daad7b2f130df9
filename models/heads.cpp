#include "models/heads.h"

#include "core/error.h"
#include "engine/ops/gather.h"
#include "engine/ops/ops.h"
#include "models/folded_conv.h"
#include "models/weight_tensors.h"

namespace vkpose {
namespace {

void expect_features(Graph& g, Tensor t, const char* what, int64_t channels, int64_t rows) {
  const TensorDesc& d = g.desc(t);
  if (!is_float(d.dtype) || d.rank() != 2 || d.dim(1) != channels || (rows >= 0 && d.dim(0) != rows))
    throw Error(std::string(what) + " must be f32/f16 [" + (rows >= 0 ? std::to_string(rows) : "N") + ", " +
                std::to_string(channels) + "] (got " + d.str() + ")");
}

const char* const kHeads[] = {"rgbd_seg_layer", "ctr_ofst_layer", "kp_ofst_layer"};

// The first layer of all three heads as one GEMM over the fused features (they share their
// input): weights side by side [fused, 3 * hidden], so the features are read once.
Tensor first_layers(Graph& g, const ModelWeights& w, Tensor fused) {
  const int64_t in = w.config().fused_dim(), hidden = w.config().head_hidden, heads = 3;
  std::vector<float> weight(size_t(in * heads * hidden)), bias;
  for (int64_t h = 0; h < heads; ++h) {
    const std::string p = std::string(kHeads[h]) + ".0.conv";
    const std::vector<float> wh = w.f32(p + ".weight"), bh = w.f32(p + ".bias");
    for (int64_t i = 0; i < in; ++i)
      for (int64_t j = 0; j < hidden; ++j) weight[size_t(i * heads * hidden + h * hidden + j)] = wh[size_t(i * hidden + j)];
    bias.insert(bias.end(), bh.begin(), bh.end());
  }
  const auto scope = g.scope("first_layers");
  return ops::matmul(g, fused, weight_constant(g, "heads.0.conv.weight", {in, heads * hidden}, weight),
                     g.constant("heads.0.conv.bias", {heads * hidden}, bias), {Activation::Relu});
}

// Layers 1..3 of head `index`, reading its columns of the shared first layer in place.
Tensor head(Graph& g, const ModelWeights& w, Tensor first, int index) {
  const std::string name = kHeads[index];
  const WeightTensors weight(g, w);
  const auto scope = g.scope(name);
  Tensor x = ops::matmul_columns(g, first, index * w.config().head_hidden, weight(name + ".1.conv.weight"),
                                 weight(name + ".1.conv.bias"), {Activation::Relu});
  x = add_folded_conv(g, w, x, name + ".2.conv", {Activation::Relu});
  // The outputs (segmentation logits and offsets, MeanShift's input) are stored f32 in any float
  // storage: the offsets are added to point coordinates of ~1 m, where fp16 resolves 0.5 mm.
  const FloatStorageScope f32(g, DType::F32);
  return add_folded_conv(g, w, x, name + ".3.conv");
}

}  // namespace

Tensor add_fused_features(Graph& g, const ModelWeights& w, Tensor image, Tensor point) {
  const ModelConfig& c = w.config();
  expect_features(g, image, "add_fused_features: image", c.uper_channels, -1);
  expect_features(g, point, "add_fused_features: point", c.point_feature_dim(), g.desc(image).dim(0));
  const auto scope = g.scope("fuse");
  return ops::concat(g, {{image}, {point}}, "fuse.rgbd_emb");
}

HeadTensors add_heads(Graph& g, const ModelWeights& w, Tensor fused) {
  expect_features(g, fused, "add_heads: fused", w.config().fused_dim(), -1);
  const auto scope = g.scope("head");
  const Tensor first = first_layers(g, w, fused);
  return {head(g, w, first, 0), head(g, w, first, 1), head(g, w, first, 2)};
}

}  // namespace vkpose
