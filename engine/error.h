// Exceptions thrown by the engine. Every message names the op, buffer, tensor or file involved.
#pragma once
#include <stdexcept>
#include <string>

#include <vulkan/vulkan.h>

namespace vkpose {

// Any engine failure: a bad argument, a shape mismatch, a missing device.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A Vulkan call failed; `result()` tells why (device lost, out of memory, timeout, ...).
class VulkanError : public Error {
 public:
  VulkanError(VkResult result, const std::string& what);
  VkResult result() const { return result_; }
  const std::string& context() const { return context_; }  // the message without the result's name

 private:
  VkResult result_;
  std::string context_;
};

class OutOfDeviceMemory : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

class DeviceLost : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

// Submitted work did not finish within the wait's limit (VK_TIMEOUT); it may still be running.
class DeviceTimeout : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

const char* vk_result_name(VkResult result);

// Throws the matching VulkanError subclass when `result` is not VK_SUCCESS.
void vk_check(VkResult result, const std::string& context);

// Throws `e` again as its own class (a DeviceLost stays a DeviceLost), `prefix` before its message.
[[noreturn]] void rethrow_prefixed(const VulkanError& e, const std::string& prefix);

}  // namespace vkpose
