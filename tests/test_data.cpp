#include "tests/test_data.h"

#include <cstdlib>

namespace vkpose {
namespace {

std::string from_environment(const char* name, const char* compiled_in) {
  const char* v = std::getenv(name);
  return v && *v ? v : compiled_in;
}

}  // namespace

std::string test_data_dir() { return from_environment("VKPOSE_TEST_DATA_DIR", VKPOSE_TEST_DATA_DIR); }
std::string golden_lm_dir() { return from_environment("VKPOSE_GOLDEN_LM_DIR", VKPOSE_GOLDEN_LM_DIR); }

}  // namespace vkpose
