// Device profiles: the limits and features of named real devices. With VKPOSE_DEVICE_PROFILE=NAME
// the Context clamps the capability record it read to the profile (limits = min, feature bits
// and subgroup operations AND-ed, API version = min, kernel preferences = the profile's record), so every
// choice the engine makes from DeviceCaps is the one it would make on that device, and the
// recorder rejects what that device would reject. Timing and the subgroup size stay lavapipe's.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

namespace vkpose {

struct DeviceCaps;

struct DeviceProfile {
  const char* name;
  const char* device;  // the real device and driver it describes
  const char* note;    // one line: what limits SwinDePose there
  uint32_t api_version;
  uint64_t max_storage_buffer_range, max_texel_buffer_elements;
  uint32_t max_push_constants_size, max_shared_memory, max_workgroup_invocations;
  uint32_t max_workgroup_count[3], max_workgroup_size[3];
  uint32_t max_per_stage_storage_buffers, max_per_stage_sampled_images, max_bound_descriptor_sets;
  uint32_t subgroup_size;  // informational: lavapipe's own size stays in effect
  VkSubgroupFeatureFlags subgroup_ops;
  VkShaderStageFlags subgroup_stages;
  bool storage_buffer_16bit, shader_float16;
  bool shader_int8, shader_int16, shader_int64, shader_float64;  // shader arithmetic types
  bool timestamps;  // timestamp queries on the compute queue (timestampComputeAndGraphics)
  bool verified;    // every number read from the driver's source (false: from memory, unverified)
  uint64_t memory_budget_bytes;  // the board's RAM share / the card's VRAM the engine may use
  double submission_budget_ms;   // kernel-driver job timeout or watchdog, with margin
  double work_gflops, work_gbytes_per_s;  // rates that estimate a dispatch's time (conservative)
};

const std::vector<DeviceProfile>& device_profiles();
// Throws an Error listing the valid names when `name` is not one.
const DeviceProfile& find_device_profile(const std::string& name);
// The capability record as the engine sees it on `profile`'s device, run on `real`.
DeviceCaps apply_device_profile(const DeviceCaps& real, const DeviceProfile& profile);

}  // namespace vkpose
