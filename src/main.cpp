// The vkpose command line.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/ops/gemm.h"
#include "engine/pipeline.h"

namespace {

const char* kUsage =
    "usage: vkpose <command> [options]\n"
    "  info [--all]    the Vulkan device vkpose would use and its capabilities (--all: every device)\n"
    "environment: VKPOSE_DEVICE=<index|name substring>, VKPOSE_VALIDATION=1, VKPOSE_NO_PIPELINE_CACHE=1\n";

int cmd_info(const std::vector<std::string>& args) {
  bool all = false;
  for (const auto& a : args) {
    if (a == "--all") all = true;
    else throw vkpose::Error("info: unknown option '" + a + "'");
  }
  if (all) {
    for (const auto& caps : vkpose::Context::enumerate_devices(vkpose::ContextOptions::from_environment()))
      std::printf("%s\n", caps.summary().c_str());
    return 0;
  }
  vkpose::Context ctx;
  std::printf("selected %s", ctx.caps().summary().c_str());
  std::printf("  gemm tile: %s\n", vkpose::GemmTiling::for_device(ctx.caps()).str().c_str());
  std::printf("  pipeline cache: %s\n", ctx.pipelines().cache_path().empty() ? "off" : ctx.pipelines().cache_path().c_str());
  std::printf("  validation: %s\n", ctx.validation_enabled() ? "on" : "off");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (cmd == "info") return cmd_info(args);
    std::fprintf(stderr, "vkpose: unknown command '%s'\n%s", cmd.c_str(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vkpose %s: error: %s\n", cmd.c_str(), e.what());
    return 1;
  }
}
