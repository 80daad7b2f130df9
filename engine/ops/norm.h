// Row-wise normalisations over the last dimension: LayerNorm (with affine) and softmax.
#pragma once
#include "engine/op.h"

namespace vkpose {

// inputs {x [..., C], gamma [C], beta [C]}
class LayerNorm : public Op {
 public:
  explicit LayerNorm(float eps = 1e-5f) : eps_(eps) {}
  std::string kind() const override { return "layer_norm"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  float eps_;
};

class Softmax : public Op {
 public:
  std::string kind() const override { return "softmax"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

}  // namespace vkpose
