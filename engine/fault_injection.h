// A test hook that makes the driver fail on cue, so that tests see how a lost device, an
// exhausted device memory and a GPU that never finishes surface (src/api turns each into its own
// error and refuses frames after the first two). $VKPOSE_INJECT_FAULT names one fault:
//   submit:K  the K-th queue submission of the process returns VK_ERROR_DEVICE_LOST
//   alloc:K   the K-th device-memory allocation and every later one return
//             VK_ERROR_OUT_OF_DEVICE_MEMORY (memory that ran out stays out)
//   wait:K    the K-th wait for a submission returns VK_TIMEOUT (the work itself still runs)
// K counts from 1; a submission or wait fault fires once. Unset, a hook costs one atomic load.
#pragma once
#include <vulkan/vulkan.h>

namespace vkpose {

enum class FaultPoint { Submit, Allocate, Wait };

// VK_SUCCESS: make the call; otherwise the result to return instead of making it.
VkResult injected_fault(FaultPoint point);

// Replaces the environment's fault (and restarts the count): `nth` = 0 injects none.
void inject_fault(FaultPoint point, int nth);

}  // namespace vkpose
