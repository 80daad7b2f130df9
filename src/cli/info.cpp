// vkpose info [--all] [--model M.vkpw]
#include <cstdio>

#include "engine/device.h"
#include "engine/ops/gemm.h"
#include "engine/pipeline.h"
#include "src/cli/commands.h"
#include "src/cli/options.h"
#include "src/model_weights.h"

namespace vkpose {

int cmd_info(const std::vector<std::string>& args) {
  Options o(args, {"--model"}, {"--all"});
  if (o.has("--model")) std::printf("%s", ModelWeights::load(o.get("--model")).summary().c_str());
  if (o.flag("--all")) {
    for (const auto& caps : Context::enumerate_devices())
      std::printf("%s\n", caps.summary().c_str());
    return 0;
  }
  Context ctx;
  std::printf("selected %s", ctx.caps().summary().c_str());
  std::printf("  gemm tile: %s\n", GemmTiling::for_device(ctx.caps()).str().c_str());
  std::printf("  pipeline cache: %s\n", ctx.pipelines().cache_path().empty() ? "off" : ctx.pipelines().cache_path().c_str());
  std::printf("  validation: %s\n", ctx.validation_enabled() ? "on" : "off");
  return 0;
}

}  // namespace vkpose
