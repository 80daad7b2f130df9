// The vkpose subcommands. Each returns the exit code and throws vkpose::Error with a one-line
// message on bad input (src/main.cpp prints it and exits 1).
#pragma once
#include <string>
#include <vector>

namespace vkpose {

int cmd_info(const std::vector<std::string>& args);
int cmd_estimate(const std::vector<std::string>& args);
int cmd_dump(const std::vector<std::string>& args);
int cmd_bench(const std::vector<std::string>& args);
int cmd_eval(const std::vector<std::string>& args);
int cmd_tune(const std::vector<std::string>& args);

}  // namespace vkpose
