// The BOP'19 results CSV reader.
#include "src/io/bop_results.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vkpose::fuzz::write_input(data, size, ".csv");
  vkpose::fuzz::expect_clean([&] { vkpose::read_bop_results(path); });
  return 0;
}
