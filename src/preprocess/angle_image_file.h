// The normal-angle image read from a file, to be fed to the network instead of the engine's own
// (vkpose dump --angles: parity runs replay the reference's angle codes, so that a code that a
// float32 quotient rounds the other way is reported as a preprocessing difference and the network
// stages are compared on identical inputs).
#pragma once
#include <string>
#include <vector>

#include "models/format/model_weights.h"

namespace vkpose {

// A safetensors file with the U8 tensor pre.nrm_angles [1, 3, H, W] (the golden layout; other
// tensors ignored) for the model's H x W. Returns the codes as the graph's angle image, f32
// [H, W, 3]. Throws naming the file and the tensor when it is missing or of another dtype or shape.
std::vector<float> read_angle_image(const std::string& path, const ModelConfig& config);

}  // namespace vkpose
