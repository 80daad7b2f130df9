// The normals -> angles -> angle-image nodes alone, run once on a given depth image: shared by
// the kernel tests (random depth) and the real-sensor tests.
#pragma once
#include <vector>

#include "engine/device.h"

namespace vkpose::test {

struct NormalOutputs {
  std::vector<float> raw;  // plane-fit normals before the medians, [H, W, 4] (w unused)
  std::vector<float> normals, angles, image;
};

NormalOutputs run_normals(Context& ctx, const std::vector<float>& depth, int h, int w, float fx, float fy,
                          float raw_per_mm);

}  // namespace vkpose::test
