// Elementwise ops over contiguous f32/f16 tensors: x + y (same shape) and activations.
#pragma once
#include "engine/op.h"
#include "engine/ops/gemm.h"

namespace vkpose {

class Add : public Op {
 public:
  std::string kind() const override { return "add"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

class Activate : public Op {
 public:
  explicit Activate(Epilogue e) : e_(e) {}
  std::string kind() const override { return activation_name(e_.act); }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  Epilogue e_;
};

}  // namespace vkpose
