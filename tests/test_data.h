// Where the tests' data lies: the source tree's tests/data and the build's LineMod golden set as
// compiled in, unless $VKPOSE_TEST_DATA_DIR / $VKPOSE_GOLDEN_LM_DIR name other folders (the copy
// in a device bundle, tools/device_bundle.sh, run on a machine without the source tree).
#pragma once
#include <string>

namespace vkpose {

std::string test_data_dir();
std::string golden_lm_dir();

}  // namespace vkpose
