#include "src/io/color_image.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"

namespace vkpose {

ColorImage read_color_png(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": colour image not found (or not a regular file)");
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path + ": cannot decode the colour image");
  if (m.depth() != CV_8U) throw InputError(path + ": colour image is not 8-bit (an 8-bit RGB PNG is expected)");
  if (m.channels() != 3 && m.channels() != 4)
    throw InputError(path + ": colour image has " + std::to_string(m.channels()) + " channel(s), expected 3 (RGB)");
  ColorImage c;
  c.width = m.cols;
  c.height = m.rows;
  c.rgb.resize(size_t(m.rows) * m.cols * 3);
  const int ch = m.channels();
  for (int r = 0; r < m.rows; ++r) {
    const uint8_t* row = m.ptr<uint8_t>(r);
    for (int col = 0; col < m.cols; ++col)
      for (int k = 0; k < 3; ++k) c.rgb[(size_t(r) * m.cols + col) * 3 + k] = row[col * ch + (2 - k)];  // OpenCV is BGR
  }
  return c;
}

}  // namespace vkpose
