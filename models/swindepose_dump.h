// The SwinDePose graph's stages under the reference's golden names and PyTorch layouts
// (weights_converter/README.md): what `vkpose dump` writes for weights_converter/verification/verify.py. The
// one table of the network's tensor names.
#pragma once
#include <string>
#include <vector>

#include "engine/graph.h"
#include "models/format/model_weights.h"
#include "models/format/tensor_file.h"
#include "models/swindepose.h"

namespace vkpose {

// How a graph tensor becomes its golden tensor.
enum class DumpLayout {
  Same,           // the same values in the same order (the golden shape may add unit axes)
  ChannelsFirst,  // [rows, C] -> [C, rows]
  AngleCodes,     // f32 [H, W, 3] codes -> u8 [1, 3, H, W]
  Keypoints,      // [N, kps * 3] -> [kps, N, 3]
};

struct DumpEntry {
  std::string golden;
  Tensor tensor;
  DumpLayout layout;
  Shape golden_shape;
};

// Makes every stage of `net` a graph output (before Graph::compile) and returns the table.
std::vector<DumpEntry> add_dump_outputs(Graph& g, const SwinDePoseGraph& net, const ModelConfig& config);

// The last run's value of each entry, in its golden layout.
std::vector<TensorBlob> read_dump(const Program& program, const std::vector<DumpEntry>& table);

}  // namespace vkpose
