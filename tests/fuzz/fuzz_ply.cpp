// The PLY mesh reader (ascii and binary little-endian).
#include "src/io/ply_mesh.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vkpose::fuzz::write_input(data, size, ".ply");
  vkpose::fuzz::expect_clean([&] { vkpose::read_ply(path); });
  return 0;
}
