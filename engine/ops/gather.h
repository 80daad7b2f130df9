// Row gathers over [rows, C] tensors (point features, neighbourhoods), all on shaders/gather_rows.comp:
// channel concatenation whose parts may be gathered rows, and max-pooling over gathered rows.
#pragma once
#include <string>
#include <vector>

#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// Concatenation along the last dimension. Part i is either a dense f32 tensor [L..., C_i], or
// (indexed[i]) the rows of an f32 tensor x [M, C_i] picked by an i32 index [L...]: out[l] =
// x[index[l]], so a gather followed by a concat costs one pass. An indexed part takes two inputs
// {x, index}, a dense part one. Every part must have the same number of rows (the product of its
// leading dimensions L); the output has the first part's leading shape: [L..., sum C_i].
// Indices outside [0, M) are clamped (a wrong row, never an out-of-bounds read).
class Concat : public Op {
 public:
  explicit Concat(std::vector<bool> indexed) : indexed_(std::move(indexed)) {}
  std::string kind() const override { return "concat"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  std::vector<bool> indexed_;
};

// out[r, c] = max over k of x[index[r, k], c]: x [M, C] f32, index [R, K] i32 -> [R, C]
// (neighbourhood max-pooling; indices clamped as for Concat).
class GatherMax : public Op {
 public:
  std::string kind() const override { return "gather_max"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

namespace ops {

// A part of concat(): `x` itself, or with `index` valid, the rows x[index].
struct ConcatPart {
  Tensor x;
  Tensor index = {};
};

Tensor concat(Graph& g, const std::vector<ConcatPart>& parts, const std::string& name = "");
// x [M, C], index [L...] i32 -> [L..., C]
Tensor gather_rows(Graph& g, Tensor x, Tensor index, const std::string& name = "");
// x [M, C], index [R, K] i32 -> [R, C]
Tensor gather_max(Graph& g, Tensor x, Tensor index, const std::string& name = "");

}  // namespace ops
}  // namespace vkpose
