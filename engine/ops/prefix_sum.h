// Exclusive prefix sum of int32 values (counting-sort offsets, compaction).
#pragma once
#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// Records y[i] = x[0] + ... + x[i-1] for i < n (one dispatch, one workgroup). Both regions must
// be padded to 16 bytes (the shader moves ivec4s); y may not overlap x.
void record_exclusive_scan(RecordContext& ctx, const BufferRegion& x, const BufferRegion& y, int64_t n);

// i32 [n] -> i32 [n], the exclusive prefix sum (int32 wrap-around on overflow).
class ExclusiveScan : public Op {
 public:
  std::string kind() const override { return "exclusive_scan"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
};

namespace ops {
Tensor exclusive_scan(Graph& g, Tensor x, const std::string& name = "");
}  // namespace ops

}  // namespace vkpose
