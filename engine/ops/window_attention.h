// Shifted-window multi-head self-attention over a channels-last token grid (Swin's W-MSA and
// SW-MSA): inputs {qkv [h, w, 3C], qkv_bias [3C], relative_position_bias_table [(2ws-1)^2, heads]}
// -> [h, w, C] (before the output projection). The grid is zero-padded to whole windows after
// the caller's LayerNorm, so a padded token's q/k/v is the QKV bias; padded tokens are keys and
// values but are not masked (as in mmseg). With shift > 0 the grid is rolled by -shift and
// keys from other regions get `mask_value` added.
#pragma once
#include "engine/kernel_preferences.h"
#include "engine/op.h"

namespace vkpose {

struct WindowAttentionParams {
  int heads = 1;
  int window = 7;
  int shift = 0;
  float mask_value = -100.f;
};

// A window attention as recorded, for the tuner (engine/tuning.h): its parameters and inputs.
struct AttentionProblem {
  WindowAttentionParams params;
  std::vector<TensorDesc> inputs;  // {qkv, qkv_bias, relative position bias table}
};

// The variants a tuner may choose between (engine/kernel_preferences.h): the parity tests run each.
std::vector<AttentionQueries> attention_query_candidates();

class WindowAttention : public Op {
 public:
  explicit WindowAttention(WindowAttentionParams p) : p_(p) {}
  std::string kind() const override { return p_.shift ? "sw_msa" : "w_msa"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  WindowAttentionParams p_;
};

}  // namespace vkpose
