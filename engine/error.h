// Vulkan results as vkpose errors (core/error.h): the DeviceError subclass a result means, with a
// message naming the call or the work that failed and the result.
#pragma once
#include <string>

#include <vulkan/vulkan.h>

#include "core/error.h"

namespace vkpose {

const char* vk_result_name(VkResult result);

// Throws "<context> (<result's name>)" as OutOfDeviceMemory (device or host memory), DeviceLost,
// DeviceTimeout (VK_TIMEOUT), or else DeviceError.
[[noreturn]] void throw_vk_error(VkResult result, const std::string& context);

// throw_vk_error unless `result` is VK_SUCCESS.
void vk_check(VkResult result, const std::string& context);

// Throws `e` again as its own class (a DeviceLost stays a DeviceLost), `prefix` before its message.
[[noreturn]] void rethrow_prefixed(const DeviceError& e, const std::string& prefix);

}  // namespace vkpose
