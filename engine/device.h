// Vulkan instance and device selection; the Context that owns the device and the engine-wide
// services. The capability record it reads once at start-up is engine/device_caps.h.
#pragma once
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "engine/device_caps.h"
#include "engine/startup_trace.h"

namespace vkpose {

class Allocator;
class PipelineStore;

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
  // context prints those to stderr when it is destroyed), so a program can fail on them. The
  // messages of a context's destruction count too: the layer's object tracker reports there
  // every Vulkan object the context did not destroy.
  static int unclaimed_validation_messages();
  // Those messages, which are then no longer unclaimed (a test that leaks on purpose takes them).
  static std::vector<std::string> take_unclaimed_validation_messages();
  // Contexts alive in this process (a released estimator's device is gone).
  static int live_contexts();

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
