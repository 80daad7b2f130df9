// Runs another program and captures its stdout (vkpose bench --compare-pytorch runs the PyTorch
// reference this way): argv without a shell, some environment variables removed for the child
// only, its stderr passed through.
#pragma once
#include <string>
#include <vector>

namespace vkpose {

// Throws naming argv[0] when it cannot start, is killed, or exits non-zero.
std::string run_and_capture(const std::vector<std::string>& argv, const std::vector<std::string>& unset_env);

}  // namespace vkpose
