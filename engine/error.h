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

 private:
  VkResult result_;
};

class OutOfDeviceMemory : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

class DeviceLost : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

const char* vk_result_name(VkResult result);

// Throws the matching VulkanError subclass when `result` is not VK_SUCCESS.
void vk_check(VkResult result, const std::string& context);

}  // namespace vkpose
