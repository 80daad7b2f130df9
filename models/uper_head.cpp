#include "models/uper_head.h"

#include "engine/ops/gather.h"
#include "engine/ops/ops.h"
#include "engine/ops/resample.h"
#include "engine/ops/winograd.h"

namespace vkpose {
namespace {

const Epilogue kRelu{Activation::Relu};

// ConvModule without norm: conv (with bias) + ReLU. The 3x3 convolutions are two thirds of the
// branch's FLOPs: they run as Winograd F(4x4, 3x3) (4x fewer multiplies) when asked and the
// channel counts allow it.
enum class Conv { k1x1, k3x3, k3x3Winograd };

Tensor conv_module(const WeightTensors& w, Tensor x, const std::string& prefix, Conv kind) {
  Graph& g = w.graph();
  const std::string weight = prefix + ".conv.weight";
  Tensor bias = w(prefix + ".conv.bias");
  if (kind == Conv::k1x1) return ops::matmul(g, x, w(weight), bias, kRelu);
  const Shape& shape = w.weights().tensor(weight).shape;  // [3, 3, Cin, Cout]
  if (kind == Conv::k3x3Winograd && shape[2] % 4 == 0 && shape[3] % 4 == 0)
    return ops::conv3x3_winograd(g, x, w.weights().f32(weight), bias, kRelu, weight);
  return ops::conv2d(g, x, w(weight), bias, ConvParams::same(1, 1), kRelu);
}

Tensor resize_to(Graph& g, Tensor x, Tensor like, Tensor addend = {}) {
  const TensorDesc& d = g.desc(like);
  return ops::resize_bilinear(g, x, d.dim(0), d.dim(1), addend);
}

}  // namespace

UperHeadOutputs add_uper_head(const WeightTensors& w, const std::vector<Tensor>& x, bool winograd) {
  const Conv k3x3 = winograd ? Conv::k3x3Winograd : Conv::k3x3;
  Graph& g = w.graph();
  const ModelConfig& c = w.weights().config();
  const size_t levels = x.size();
  const auto uper = g.scope("uper");
  // Pyramid pooling on the last stage: pool, 1x1 conv + ReLU, resize back, concatenate.
  const Tensor top = x.back();
  std::vector<ops::ConcatPart> ppm = {{top}};
  std::vector<Tensor> lateral(levels);
  Tensor ppm_features;
  {
    const auto scope = g.scope("ppm");
    for (size_t i = 0; i < c.uper_pool_scales.size(); ++i) {
      const int s = c.uper_pool_scales[i];
      Tensor pooled = ops::adaptive_avg_pool(g, top, s, s);
      ppm.push_back({resize_to(g, conv_module(w, pooled, "psp_head.psp_modules." + std::to_string(i) + ".1", Conv::k1x1), top)});
    }
    ppm_features = ops::concat(g, ppm);
  }
  {
    const auto scope = g.scope("psp_bottleneck");  // each 3x3 convolution gets a scope of its own in the profile
    lateral[levels - 1] = conv_module(w, ppm_features, "psp_head.bottleneck", k3x3);
  }
  {
    const auto scope = g.scope("laterals");
    for (size_t i = 0; i + 1 < levels; ++i)
      lateral[i] = conv_module(w, x[i], "psp_head.lateral_convs." + std::to_string(i), Conv::k1x1);
    for (size_t i = levels - 1; i > 0; --i)  // top-down: each level gets the updated coarser one
      lateral[i - 1] = resize_to(g, lateral[i], lateral[i - 1], lateral[i - 1]);
  }
  std::vector<ops::ConcatPart> fpn;
  for (size_t i = 0; i < levels; ++i) {
    Tensor f = lateral[i];
    if (i + 1 < levels) {
      const auto scope = g.scope("fpn_conv" + std::to_string(i));
      f = conv_module(w, lateral[i], "psp_head.fpn_convs." + std::to_string(i), k3x3);
    }
    const auto scope = g.scope("fpn_resize");
    fpn.push_back({i == 0 ? f : resize_to(g, f, lateral[0])});
  }
  const auto scope = g.scope("fpn_bottleneck");
  Tensor out = conv_module(w, ops::concat(g, fpn), "psp_head.fpn_bottleneck", k3x3);
  return {lateral[levels - 1], out};
}

}  // namespace vkpose
