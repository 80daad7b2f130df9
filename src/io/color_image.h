// 8-bit colour PNGs for models that see the colour image (image_modality "rgb", the released
// YCB-Video loader): RGB order, as PIL gives it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

struct ColorImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major [height, width, 3], R G B
};

// Throws naming the file when it is missing, not an image, not 8-bit, or not 3/4-channel (an
// alpha channel is dropped, as the official loader's [:, :, :3] does).
ColorImage read_color_png(const std::string& path);

}  // namespace vkpose
