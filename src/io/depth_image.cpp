#include "src/io/depth_image.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/input_file.h"

namespace vkpose {

DepthImage read_depth_png(const std::string& path) {
  require_regular_file(path, "depth image");
  // Only PNG reaches OpenCV: imread would also run its TIFF, JPEG 2000, EXR, ... decoders.
  char magic[8] = {};
  std::ifstream(path, std::ios::binary).read(magic, 8);
  if (std::memcmp(magic, "\x89PNG\r\n\x1a\n", 8) != 0) throw InputError(path + ": depth image is not a PNG file");
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path + ": cannot decode the depth image");
  if (m.channels() != 1)
    throw InputError(path + ": depth image has " + std::to_string(m.channels()) + " channels, expected 1");
  if (m.depth() != CV_16U) throw InputError(path + ": depth image is not 16-bit unsigned (uint16 PNG expected)");
  DepthImage d;
  d.width = m.cols;
  d.height = m.rows;
  d.data.resize(size_t(m.rows) * m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) d.data[size_t(r) * m.cols + c] = m.at<uint16_t>(r, c);
  return d;
}

void write_depth_png(const std::string& path, const DepthImage& depth) {
  if (depth.width <= 0 || depth.height <= 0 || depth.data.size() != size_t(depth.width) * depth.height)
    throw InputError(path + ": depth image of " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                " with " + std::to_string(depth.data.size()) + " values");
  cv::Mat m(depth.height, depth.width, CV_16UC1, const_cast<uint16_t*>(depth.data.data()));
  const std::string tmp = path + ".tmp.png";
  if (!cv::imwrite(tmp, m)) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write the depth image");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace vkpose
