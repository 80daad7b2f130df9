// The depth PNG reader (OpenCV's decoder underneath, then vkpose's checks and copy).
#include "src/io/depth_image.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vkpose::fuzz::write_input(data, size, ".png");
  vkpose::fuzz::expect_clean([&] { vkpose::read_depth_png(path); });
  return 0;
}
