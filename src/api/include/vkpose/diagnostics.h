// What the devices, device profiles and model files are, and a frame's every intermediate for a
// parity check against the PyTorch reference (weights_converter/verification/verify.py). What `vkpose info` and
// `vkpose dump` print and write; a robot node needs none of it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <vkpose/vkpose.h>

namespace vkpose {

// One emulated device (VKPOSE_DEVICE_PROFILE=<name> narrows the real device's limits to it).
struct DeviceProfileInfo {
  std::string name, device, note;
  bool verified = true;  // false: its numbers are from memory, not read from the driver
};
std::vector<DeviceProfileInfo> list_device_profiles();

// A multi-line summary of every Vulkan device (limits, subgroups, 16-bit storage, memory).
std::vector<std::string> device_summaries();
// The device an Estimator with these settings would use, its GEMM tile, the pipeline cache file
// and whether validation is on.
std::string selected_device_summary(const EstimatorSettings& settings = {});
// What a model file expects and recognises, read without starting a device.
ModelSummary model_summary(const std::string& path);
// A weights file's configuration, objects and tensors; `verify_checksum` also checks its data
// against the stored SHA-256 (throws naming the file when it differs).
std::string model_file_summary(const std::string& path, bool verify_checksum = false);

// Messages the Khronos validation layer has reported in this process (validation on:
// EstimatorSettings::validation or $VKPOSE_VALIDATION=1); each was also printed to stderr.
int validation_message_count();

// Vulkan devices (one per live Estimator) this process holds now.
int live_device_count();

struct DumpSettings {
  uint32_t seed = 0;          // the point selection's seed
  std::string choose_file;    // the reference's point selection (int32 pixel indices) instead
  std::string indices_file;   // the reference's KNN indices (safetensors) instead of the engine's
  std::string angles_file;    // the reference's normal-angle image (safetensors pre.nrm_angles) fed
                              // to the network instead of the engine's (the dump's pre.* stay its own)
  Precision precision = Precision::FP32;  // the network's storage (verify.py --precision)
};
// Runs one frame of the depth's own size (no camera mapping) with every intermediate kept and
// writes them to `out_path` (safetensors, the names weights_converter/README.md lists). `color`:
// colour models only.
void dump_intermediates(const std::string& model_path, const DepthU16& depth, const Intrinsics& camera,
                        const ColorRgb8* color, const DumpSettings& settings, const std::string& out_path);

}  // namespace vkpose
