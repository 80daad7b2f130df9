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
#include "src/model_weights.h"

namespace {

const char* kUsage =
    "usage: vkpose <command> [options]\n"
    "  info [--all] [--model M.vkpw]\n"
    "                  the Vulkan device vkpose would use and its capabilities (--all: every\n"
    "                  device); with --model, a summary of that weights file\n"
    "environment: VKPOSE_DEVICE=<index|name substring>, VKPOSE_VALIDATION=1, VKPOSE_NO_PIPELINE_CACHE=1\n";

int cmd_info(const std::vector<std::string>& args) {
  bool all = false;
  std::string model;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--all") all = true;
    else if (args[i] == "--model" && i + 1 < args.size()) model = args[++i];
    else throw vkpose::Error("unknown option '" + args[i] + "'");
  }
  if (!model.empty()) std::printf("%s", vkpose::ModelWeights::load(model).summary().c_str());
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
