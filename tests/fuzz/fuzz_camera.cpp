// Camera intrinsics: the "fx,fy,cx,cy" argument and the camera JSON file (fx.. or BOP cam_K).
// The first byte picks which: even = the argument text, odd = a file.
#include "src/io/camera.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  if (data[0] % 2 == 0) {
    const std::string spec(reinterpret_cast<const char*>(data + 1), size - 1);
    if (spec.find('/') != std::string::npos || spec.find('\0') != std::string::npos) return 0;  // not a path
    vkpose::fuzz::expect_clean([&] { vkpose::parse_camera(spec); });
  } else {
    const std::string path = vkpose::fuzz::write_input(data + 1, size - 1, ".json");
    vkpose::fuzz::expect_clean([&] { vkpose::parse_camera(path); });
  }
  return 0;
}
