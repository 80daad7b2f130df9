// 16-bit depth PNGs (row-major, one channel; the unit is the dataset's: LM/BOP mm, YCB 0.1 mm).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

struct DepthImage {
  int width = 0, height = 0;
  std::vector<uint16_t> data;  // row-major [height, width]; 0 = no measurement
  uint16_t at(int row, int col) const { return data[size_t(row) * width + col]; }
};

// Throws naming the file when it is missing, not a regular file, not a PNG (checked by its
// signature before OpenCV decodes anything), not single-channel or not 16-bit.
DepthImage read_depth_png(const std::string& path);
// Writes a 16-bit grey PNG; writes to a temporary name first so that a failure leaves nothing.
void write_depth_png(const std::string& path, const DepthImage& depth);

}  // namespace vkpose
