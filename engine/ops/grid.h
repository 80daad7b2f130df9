// Workgroup grids for 1-D problems: the group count is folded into y, then z, wherever it
// exceeds the device's maxComputeWorkGroupCount[0] (65,535 is all Vulkan guarantees), and
// shaders recover the flat index with flat_invocation_index() (shaders/grid.glsl), bounds-checking
// it (the folded grid may hold a few groups more than the problem).
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "engine/device.h"
#include "core/error.h"
#include "engine/op.h"

namespace vkpose {

inline std::array<uint32_t, 3> grid_1d(const DeviceCaps& caps, int64_t invocations, int local) {
  const uint64_t groups = div_up(invocations, local);
  const uint64_t mx = caps.max_workgroup_count[0], my = caps.max_workgroup_count[1], mz = caps.max_workgroup_count[2];
  const uint64_t z = (groups + mx * my - 1) / (mx * my), rows = (groups + z - 1) / z;  // rows <= mx * my
  const uint64_t y = (rows + mx - 1) / mx, x = (rows + y - 1) / y;
  if (z > mz)
    throw Error(std::to_string(groups) + " workgroups exceed the device's maxComputeWorkGroupCount (" +
                std::to_string(mx) + ", " + std::to_string(my) + ", " + std::to_string(mz) + ")");
  return {uint32_t(x), uint32_t(y), uint32_t(z)};
}

// Workgroup size of a kernel that runs as one workgroup (a reduction or scan over all its
// invocations): `preferred`, or the largest power of two the device allows when that is less
// (Vulkan guarantees 128 invocations).
inline int single_workgroup_size(const DeviceCaps& caps, int preferred) {
  const uint32_t limit = std::min(caps.max_workgroup_invocations, caps.max_workgroup_size[0]);
  int local = preferred;
  while (local > 1 && uint32_t(local) > limit) local /= 2;
  return local;
}

}  // namespace vkpose
