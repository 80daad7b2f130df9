// Workgroup grids for 1-D problems that may need more than 65535 workgroups: the count is split
// over x and y, and shaders recover the flat index with flat_invocation_index() (shaders/grid.glsl).
#pragma once
#include <array>
#include <cstdint>

#include "engine/op.h"

namespace vkpose {

inline std::array<uint32_t, 3> grid_1d(int64_t invocations, int local) {
  constexpr uint32_t kMaxX = 65535;
  const uint32_t groups = div_up(invocations, local);
  if (groups <= kMaxX) return {groups, 1, 1};
  return {kMaxX, div_up(groups, kMaxX), 1};
}

}  // namespace vkpose
