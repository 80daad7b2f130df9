#include "models/swin_transformer.h"

#include <memory>

#include "engine/ops/ops.h"
#include "engine/ops/resample.h"
#include "engine/ops/window_attention.h"

namespace vkpose {
namespace {

Tensor layer_norm(const WeightTensors& w, Tensor x, const std::string& prefix) {
  return ops::layer_norm(w.graph(), x, w(prefix + ".weight"), w(prefix + ".bias"), w.weights().config().ln_eps);
}

// Pre-norm block: x + SW-MSA(LN1(x)), then x + FFN(LN2(x)); residuals fused into the GEMMs.
Tensor swin_block(const WeightTensors& w, Tensor x, const std::string& p, int heads, bool shifted) {
  Graph& g = w.graph();
  const ModelConfig& c = w.weights().config();
  Tensor qkv_bias = w(p + "attn.w_msa.qkv.bias");
  Tensor qkv = ops::matmul(g, layer_norm(w, x, p + "norm1"), w(p + "attn.w_msa.qkv.weight"), qkv_bias);
  WindowAttentionParams attention{heads, c.window_size, shifted ? c.window_size / 2 : 0, c.shift_mask_value};
  Tensor a = g.add1(std::make_unique<WindowAttention>(attention),
                    {qkv, qkv_bias, w(p + "attn.w_msa.relative_position_bias_table")});
  x = ops::matmul(g, a, w(p + "attn.w_msa.proj.weight"), w(p + "attn.w_msa.proj.bias"), {}, "", x);
  Tensor hidden = ops::matmul(g, layer_norm(w, x, p + "norm2"), w(p + "ffn.layers.0.0.weight"),
                              w(p + "ffn.layers.0.0.bias"), {Activation::Gelu});
  return ops::matmul(g, hidden, w(p + "ffn.layers.1.weight"), w(p + "ffn.layers.1.bias"), {}, "", x);
}

// 2x2 neighbourhoods to channels (mmseg order), LayerNorm(4C), Linear(4C -> 2C, no bias).
Tensor patch_merging(const WeightTensors& w, Tensor x, const std::string& p) {
  Tensor merged = layer_norm(w, ops::patch_merge(w.graph(), x), p + "norm");
  return ops::matmul(w.graph(), merged, w(p + "reduction.weight"));
}

}  // namespace

SwinOutputs add_swin_transformer(const WeightTensors& w, Tensor image) {
  Graph& g = w.graph();
  const ModelConfig& c = w.weights().config();
  const TensorDesc& in = g.desc(image);
  // Patch embedding: 4x4/4 convolution with zero "corner" padding at the bottom/right up to a
  // multiple of the patch size, then LayerNorm. One pad_end serves both axes: any padding from
  // the needed amount up to patch-1 gives the same ceil(H / patch) outputs and the same values.
  const int pad_h = int((c.patch_size - in.dim(0) % c.patch_size) % c.patch_size);
  const int pad_w = int((c.patch_size - in.dim(1) % c.patch_size) % c.patch_size);
  const auto swin = g.scope("swin");
  Tensor x;
  {
    const auto scope = g.scope("patch_embed");
    x = ops::conv2d(g, image, w("swin_ffb.patch_embed.projection.weight"), w("swin_ffb.patch_embed.projection.bias"),
                    {c.patch_size, 0, std::max(pad_h, pad_w)});
    x = layer_norm(w, x, "swin_ffb.patch_embed.norm");
  }

  SwinOutputs out{x, {}};
  for (int s = 0; s < c.stages(); ++s) {
    const auto scope = g.scope("stage" + std::to_string(s + 1));
    const std::string stage = "swin_ffb.stages." + std::to_string(s) + ".";
    for (int b = 0; b < c.depths[s]; ++b)
      x = swin_block(w, x, stage + "blocks." + std::to_string(b) + ".", c.num_heads[s], b % 2 == 1);
    out.stages.push_back(layer_norm(w, x, "swin_ffb.norm" + std::to_string(s)));
    if (s + 1 < c.stages()) x = patch_merging(w, x, stage + "downsample.");
  }
  return out;
}

}  // namespace vkpose
