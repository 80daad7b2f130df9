// What runs the device, as reports print it: the driver's version decoded from
// VkPhysicalDeviceProperties::driverVersion (each vendor packs it differently) and, on lavapipe,
// the vector width its shaders run at.
#pragma once
#include <string>

namespace vkpose {

struct DeviceCaps;

// "Mesa 22.3.6" (Mesa's drivers, from driverInfo), "535.104.05" (NVIDIA's driverVersion),
// "M.m.p" (drivers that use Vulkan's version packing).
std::string driver_version_string(const DeviceCaps& caps);
// "<driver name>, <version>": "NVIDIA, 535.104.05"; on lavapipe with the vector width its shaders
// run at: "llvmpipe, Mesa 22.3.6, 512-bit vectors (LP_NATIVE_VECTOR_WIDTH=512 set by vkpose
// (AVX-512 host))".
std::string driver_description(const DeviceCaps& caps);

}  // namespace vkpose
