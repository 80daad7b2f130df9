#include "models/heads.h"

#include "engine/error.h"
#include "engine/ops/gather.h"
#include "models/folded_conv.h"

namespace vkpose {
namespace {

void expect_features(Graph& g, Tensor t, const char* what, int64_t channels, int64_t rows) {
  const TensorDesc& d = g.desc(t);
  if (d.dtype != DType::F32 || d.rank() != 2 || d.dim(1) != channels || (rows >= 0 && d.dim(0) != rows))
    throw Error(std::string(what) + " must be f32 [" + (rows >= 0 ? std::to_string(rows) : "N") + ", " +
                std::to_string(channels) + "] (got " + d.str() + ")");
}

Tensor head(Graph& g, const ModelWeights& w, Tensor x, const std::string& name) {
  g.set_scope("head." + name);
  for (int l = 0; l < 3; ++l) x = add_folded_conv(g, w, x, name + "." + std::to_string(l) + ".conv", {Activation::Relu});
  return add_folded_conv(g, w, x, name + ".3.conv");
}

}  // namespace

Tensor add_fused_features(Graph& g, const ModelWeights& w, Tensor image, Tensor point) {
  const ModelConfig& c = w.config();
  expect_features(g, image, "add_fused_features: image", c.uper_channels, -1);
  expect_features(g, point, "add_fused_features: point", c.point_feature_dim(), g.desc(image).dim(0));
  g.set_scope("fuse");
  Tensor fused = ops::concat(g, {{image}, {point}}, "fuse.rgbd_emb");
  g.set_scope("");
  return fused;
}

HeadTensors add_heads(Graph& g, const ModelWeights& w, Tensor fused) {
  expect_features(g, fused, "add_heads: fused", w.config().fused_dim(), -1);
  HeadTensors h{head(g, w, fused, "rgbd_seg_layer"), head(g, w, fused, "ctr_ofst_layer"),
                head(g, w, fused, "kp_ofst_layer")};
  g.set_scope("");
  return h;
}

}  // namespace vkpose
