// Which network builds an estimator tries, in order, for a device and a requested precision:
// the first that fits the device's memory budget is kept (the graph checks the budget before it
// allocates or compiles). The one place that maps a device's capabilities to that choice.
#pragma once
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/tensor.h"

namespace vkpose {

// How the network stores its activations and conv/linear weights (arithmetic is fp32 either way).
// Auto: fp16 first on devices with 16-bit storage whose kernel preferences say so (GPUs), fp32
// first otherwise (lavapipe, where fp16 measured slower); then whichever of fp32 with Winograd
// (where preferred), fp32 without, fp16 fits the device's memory budget.
enum class NetworkPrecision { Auto, F32, F16 };
const char* precision_name(NetworkPrecision p);  // "auto", "fp32", "fp16"

struct NetworkBuild {
  DType storage = DType::F32;
  bool winograd = false;  // UPerHead's 3x3 convolutions as Winograd (4x the weights; fp32 only)
};

// Throws naming the model and the device when fp16 is asked of a device without 16-bit storage.
std::vector<NetworkBuild> candidate_builds(const DeviceCaps& caps, NetworkPrecision precision, const std::string& model);

}  // namespace vkpose
