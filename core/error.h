// The errors vkpose throws, without Vulkan types: the base of every layer's errors and the types
// the public API exports (installed as <vkpose/error.h>), so that a caller can tell a bad file
// from a failed device. Every message names the file, option, op or limit involved.
#pragma once
#include <stdexcept>
#include <string>

namespace vkpose {

// Any vkpose failure: a bad argument, a shape mismatch, a model the device cannot run, ... .
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The input is at fault: a file that is missing, not a regular file, malformed or inconsistent
// (a model, depth image, camera, mesh, result or dataset file). The same input fails again.
class InputError : public Error {
 public:
  using Error::Error;
};

// The device failed: a Vulkan call returned an error, or work did not finish in time.
// `vk_result()` is the VkResult (an int here, so that this header needs no Vulkan).
class DeviceError : public Error {
 public:
  DeviceError(int vk_result, const std::string& what) : Error(what), vk_result_(vk_result) {}
  int vk_result() const { return vk_result_; }

 private:
  int vk_result_;
};

// Device or host memory ran out, or a graph does not fit the device's memory budget.
class OutOfDeviceMemory : public DeviceError {
 public:
  using DeviceError::DeviceError;
};

// The device was lost (VK_ERROR_DEVICE_LOST): every object made on it is unusable.
class DeviceLost : public DeviceError {
 public:
  using DeviceError::DeviceError;
};

// Submitted work did not finish within the wait's limit (VK_TIMEOUT, $VKPOSE_GPU_TIMEOUT_S); it
// may still be running, so the estimator that submitted it refuses further frames.
class DeviceTimeout : public DeviceError {
 public:
  using DeviceError::DeviceError;
};

}  // namespace vkpose
