#include "src/preprocess/back_projection.h"

#include <cmath>

namespace vkpose {

void back_project(const std::vector<float>& filled, int width, const PinholeCamera& k, double raw_per_m,
                  const std::vector<int32_t>& choose, std::vector<float>& xyz) {
  xyz.assign(choose.size() * 3, 0.f);
  const float scale = float(raw_per_m);
  for (size_t i = 0; i < choose.size(); ++i) {
    const int32_t pix = choose[i];
    const float z = filled[size_t(pix)] / scale;
    if (!(z > 1e-8f)) continue;
    const double u = pix % width, v = pix / width;
    const double x = (u - k.cx) * double(z) / k.fx, y = (v - k.cy) * double(z) / k.fy;
    xyz[i * 3 + 0] = std::isfinite(x) ? float(x) : 0.f;  // the official code zeroes NaN and inf
    xyz[i * 3 + 1] = std::isfinite(y) ? float(y) : 0.f;
    xyz[i * 3 + 2] = z;
  }
}

std::vector<float> back_project(const std::vector<float>& filled, int width, const PinholeCamera& k, double raw_per_m,
                                const std::vector<int32_t>& choose) {
  std::vector<float> xyz;
  back_project(filled, width, k, raw_per_m, choose, xyz);
  return xyz;
}

}  // namespace vkpose
