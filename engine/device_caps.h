// The capability record of a Vulkan device, read once at start-up (engine/device.h), clamped by a
// device profile (engine/device_profiles.h) or narrowed by tests: what kernels are planned and
// checked against.
#pragma once
#include <cstdint>
#include <string>

#include <vulkan/vulkan.h>

#include "engine/kernel_preferences.h"

namespace vkpose {

struct DeviceCaps {
  uint32_t index = 0;  // position in vkEnumeratePhysicalDevices
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  uint32_t vendor_id = 0, device_id = 0, driver_version = 0;
  VkDriverId driver_id = VkDriverId(0);
  std::string driver_name, driver_info;
  uint8_t pipeline_cache_uuid[VK_UUID_SIZE] = {};

  uint64_t max_storage_buffer_range = 0;
  uint64_t max_texel_buffer_elements = 0;
  uint32_t max_push_constants_size = 0;
  uint32_t max_shared_memory = 0;
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_count[3] = {};
  uint32_t max_workgroup_size[3] = {};
  // Descriptors one compute shader may use (uniform texel buffers count as sampled images).
  uint32_t max_per_stage_storage_buffers = 0;
  uint32_t max_per_stage_sampled_images = 0;
  uint32_t max_per_stage_resources = 0;
  uint64_t min_storage_buffer_offset_alignment = 0;
  uint64_t min_texel_buffer_offset_alignment = 0;
  uint32_t max_bound_descriptor_sets = 0;
  uint64_t device_local_bytes = 0;

  // Vulkan 1.1 properties: read only from devices that report 1.1 or later (0 / false otherwise).
  uint32_t subgroup_size = 0;
  VkSubgroupFeatureFlags subgroup_ops = 0;
  VkShaderStageFlags subgroup_stages = 0;  // stages that support subgroup_ops
  bool storage_buffer_16bit = false;
  bool shader_float16 = false;
  bool shader_int8 = false;
  bool shader_int16 = false, shader_int64 = false, shader_float64 = false;  // Vulkan 1.0 features
  // Every format vkpose reads through uniform texel buffers (R32F, RGBA32F, R32I, RGBA32UI) has
  // VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT (mandatory in Vulkan, so this is only a guard).
  bool uniform_texel_formats = false;
  // R16F and RGBA16F have it too: fp16 operands can be read through texel buffers.
  bool uniform_texel_formats_f16 = false;
  bool timestamps = false;
  float timestamp_period_ns = 0.f;
  uint32_t timestamp_valid_bits = 0;

  // Which kernel configurations to prefer: the record of the device class (lavapipe, the profile).
  KernelPreferences preferences;

  // Set by a device profile (engine/device_profiles.h), empty/zero otherwise.
  std::string profile;               // the emulated device's name
  uint64_t memory_budget_bytes = 0;  // device-local memory the engine may use (0 = all)
  // Per-submission work budget: no submission is estimated to run longer than this (0 = no
  // split). A dispatch's time is estimated as flops / gflops + bytes bound / gbytes_per_s.
  double submission_budget_ms = 0, work_gflops = 0, work_gbytes_per_s = 0;

  const char* type_name() const;
  std::string api_version_string() const;
  std::string summary() const;
  // "Mesa 22.3.6" (Mesa's drivers, from driverInfo), "535.104.05" (NVIDIA's driverVersion),
  // "M.m.p" (drivers that use Vulkan's version packing).
  std::string driver_version_string() const;
  // "<driver name>, <version>": "NVIDIA, 535.104.05"; on lavapipe with the vector width its shaders
  // run at: "llvmpipe, Mesa 22.3.6, 512-bit vectors (LP_NATIVE_VECTOR_WIDTH=512 set by vkpose
  // (AVX-512 host))". What `vkpose info` and `vkpose bench` print.
  std::string driver_description() const;  // the multi-line description printed by `vkpose info`
  // The major release of a Mesa driver (22 for "Mesa 22.3.6" in driverInfo), 0 for other drivers.
  int mesa_major() const;
  // Whether these capabilities are no more than `device`'s: limits no larger, features and
  // subgroup operations a subset, API version no later (what narrowing may produce).
  bool within(const DeviceCaps& device) const;
};

// The record of `caps`'s device class: its profile's when it emulates one, lavapipe's on lavapipe,
// the GPU default otherwise.
KernelPreferences kernel_preferences_for(const DeviceCaps& caps);

}  // namespace vkpose
