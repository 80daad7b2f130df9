#include "src/pipeline/build_policy.h"

#include "core/error.h"

namespace vkpose {

std::vector<NetworkBuild> candidate_builds(const DeviceCaps& caps, NetworkPrecision p, const std::string& model) {
  if (p == NetworkPrecision::F16 && !caps.storage_buffer_16bit)
    throw Error("the model " + model + " cannot run in fp16 on '" + caps.name +
                "': the device has no 16-bit storage (storageBuffer16BitAccess); use precision fp32 or auto");
  const NetworkBuild f32_winograd{DType::F32, true}, f32_direct{DType::F32, false}, f16{DType::F16, false};
  if (p == NetworkPrecision::F16) return {f16};
  // Winograd needs 4x the weights of the direct convolution: the direct build is the fallback.
  std::vector<NetworkBuild> builds = caps.preferences.winograd_3x3 ? std::vector{f32_winograd, f32_direct}
                                                                   : std::vector{f32_direct};
  if (p == NetworkPrecision::F32 || !caps.storage_buffer_16bit) return builds;
  if (caps.preferences.fp16_storage) builds.insert(builds.begin(), f16);
  else builds.push_back(f16);
  return builds;
}

const char* precision_name(NetworkPrecision p) {
  switch (p) {
    case NetworkPrecision::Auto: return "auto";
    case NetworkPrecision::F32: return "fp32";
    case NetworkPrecision::F16: return "fp16";
  }
  return "?";
}

}  // namespace vkpose
