#include "engine/error.h"

namespace vkpose {

const char* vk_result_name(VkResult result) {
  switch (result) {
#define VKPOSE_CASE(x) \
  case x:              \
    return #x;
    VKPOSE_CASE(VK_SUCCESS)
    VKPOSE_CASE(VK_NOT_READY)
    VKPOSE_CASE(VK_TIMEOUT)
    VKPOSE_CASE(VK_INCOMPLETE)
    VKPOSE_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    VKPOSE_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    VKPOSE_CASE(VK_ERROR_INITIALIZATION_FAILED)
    VKPOSE_CASE(VK_ERROR_DEVICE_LOST)
    VKPOSE_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    VKPOSE_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    VKPOSE_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    VKPOSE_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    VKPOSE_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    VKPOSE_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    VKPOSE_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    VKPOSE_CASE(VK_ERROR_FRAGMENTED_POOL)
    VKPOSE_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
    VKPOSE_CASE(VK_ERROR_UNKNOWN)
#undef VKPOSE_CASE
    default:
      return "VkResult(unknown)";
  }
}

void throw_vk_error(VkResult result, const std::string& context) {
  const std::string what = context + " (" + vk_result_name(result) + ")";
  switch (result) {
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
    case VK_ERROR_OUT_OF_HOST_MEMORY:
      throw OutOfDeviceMemory(result, what);
    case VK_ERROR_DEVICE_LOST:
      throw DeviceLost(result, what);
    case VK_TIMEOUT:
      throw DeviceTimeout(result, what);
    default:
      throw DeviceError(result, what);
  }
}

void vk_check(VkResult result, const std::string& context) {
  if (result != VK_SUCCESS) throw_vk_error(result, context);
}

void rethrow_prefixed(const DeviceError& e, const std::string& prefix) {
  const std::string what = prefix + e.what();
  if (dynamic_cast<const DeviceLost*>(&e)) throw DeviceLost(e.vk_result(), what);
  if (dynamic_cast<const DeviceTimeout*>(&e)) throw DeviceTimeout(e.vk_result(), what);
  if (dynamic_cast<const OutOfDeviceMemory*>(&e)) throw OutOfDeviceMemory(e.vk_result(), what);
  throw DeviceError(e.vk_result(), what);
}

}  // namespace vkpose
