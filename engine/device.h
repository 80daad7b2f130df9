// Vulkan instance and device selection, and the capability record read once at start-up.
#pragma once
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "engine/kernel_preferences.h"
#include "engine/startup_trace.h"

namespace vkpose {

class Allocator;
class PipelineStore;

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
  std::string summary() const;  // the multi-line description printed by `vkpose info`
  // Whether these capabilities are no more than `device`'s: limits no larger, features and
  // subgroup operations a subset, API version no later (what narrowing may produce).
  bool within(const DeviceCaps& device) const;
};

struct ContextOptions {
  // Read from the environment by default: VKPOSE_VALIDATION=1, VKPOSE_DEVICE=<index|name>,
  // VKPOSE_DEVICE_PROFILE=<name> (engine/device_profiles.h), VKPOSE_DEVICE_MEMORY_MIB=<MiB>.
  bool validation = false;
  std::string device_selector;
  std::string profile;
  uint64_t memory_budget_bytes = 0;  // device memory the allocator may use (0: the device's budget)
  double submission_budget_ms = -1;  // >= 0 replaces the device's or profile's budget (tests)
  static ContextOptions from_environment();
};

// Owns the instance, the chosen device, its compute queue and the engine-wide services
// (memory allocator, pipeline store). Everything else borrows a Context. A Context may be shared
// by threads: the queue, the allocator and the pipeline store each lock; a CommandList (and so a
// Program) belongs to one thread at a time.
class Context {
 public:
  explicit Context(const ContextOptions& options = ContextOptions::from_environment());
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_device_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  // What the engine plans and checks kernels against: the device's capabilities, possibly
  // narrowed (narrow_caps) to emulate a smaller device.
  const DeviceCaps& caps() const { return caps_; }
  // As the device reported them (clamped by the device profile, if any): what it was created with.
  const DeviceCaps& device_caps() const { return device_caps_; }
  // Makes the engine plan for `narrower` from now on (kernel variants, limits, refusals); throws
  // when it exceeds what the device reported. Pipelines already created stay valid.
  void narrow_caps(const DeviceCaps& narrower);
  bool validation_enabled() const { return validation_; }

  // vkQueueSubmit under the queue's lock (the queue is externally synchronized).
  VkResult submit(const std::vector<VkSubmitInfo>& batches, VkFence fence);

  Allocator& allocator() { return *allocator_; }
  PipelineStore& pipelines() { return *pipelines_; }
  StartupTrace& trace() { return trace_; }  // printed when the context is destroyed, if enabled

  // Validation-layer messages (warnings and errors) received since the last call.
  std::vector<std::string> take_validation_messages();
  void report_validation_message(std::string message);

  // How many validation messages contexts of this process reported but nobody took (a
  // context prints those to stderr when it is destroyed), so a program can fail on them.
  static int unclaimed_validation_messages();

  // Lists every physical device the loader sees, for `vkpose info --all`.
  static std::vector<DeviceCaps> enumerate_devices();

 private:
  void release();  // idempotent; also used when the constructor fails half-way

  StartupTrace trace_;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  bool validation_ = false;
  DeviceCaps caps_, device_caps_;
  std::unique_ptr<Allocator> allocator_;
  std::unique_ptr<PipelineStore> pipelines_;
  std::mutex queue_mutex_, messages_mutex_;
  std::vector<std::string> messages_;
};

}  // namespace vkpose
