// Graph constants from a converted checkpoint, by the checkpoint's own tensor names. Conv and
// linear weights (names ending in ".weight", rank >= 2) are stored in the graph's float storage
// (Graph::set_float_storage: an fp32 file runs in fp16 converted at load, an fp16 file in fp32
// widened); biases, LayerNorm parameters and the relative position bias table stay f32, as
// convert.py --fp16 keeps them (they are small, and the table is added to attention logits).
#pragma once
#include <string>

#include "engine/graph.h"
#include "models/format/model_weights.h"

namespace vkpose {

class WeightTensors {
 public:
  WeightTensors(Graph& g, const ModelWeights& w) : g_(g), w_(w) {}
  // The named tensor as a graph constant with its file shape, read from the file (and converted)
  // when the graph is compiled.
  Tensor operator()(const std::string& name) const;
  const ModelWeights& weights() const { return w_; }
  Graph& graph() const { return g_; }

 private:
  Graph& g_;
  const ModelWeights& w_;
};

// A weight the model computes from the file's (stacked or combined layers), by the same rule.
Tensor weight_constant(Graph& g, const std::string& name, const Shape& shape, std::vector<float> values);

}  // namespace vkpose
