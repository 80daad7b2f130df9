// vkpose info [--all] [--profiles] [--model M.vkpw [--verify] [--memory [--precision P]]]
#include <cstdio>
#include <stdexcept>

#include <vkpose/diagnostics.h>
#include <vkpose/vkpose.h>

#include "src/cli/commands.h"
#include "src/cli/options.h"

namespace vkpose {

int cmd_info(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--precision"}, {"--all", "--verify", "--profiles", "--memory"});
  if (o.flag("--profiles")) {  // one a line, the name first (VKPOSE_DEVICE_PROFILE takes it)
    for (const DeviceProfileInfo& p : list_device_profiles())
      std::printf("%-20s %s: %s%s\n", p.name.c_str(), p.device.c_str(), p.note.c_str(),
                  p.verified ? "" : " (unverified: limits from memory, not read from the driver)");
    return 0;
  }
  for (const char* needs_model : {"--verify", "--memory"})
    if (o.flag(needs_model) && !o.has("--model")) throw std::runtime_error(std::string(needs_model) + " needs --model M.vkpw");
  if (o.has("--precision") && !o.flag("--memory")) throw std::runtime_error("--precision needs --memory");
  if (o.has("--model")) std::printf("%s", model_file_summary(o.get("--model"), o.flag("--verify")).c_str());
  if (o.flag("--memory")) {  // the model built on the selected device: what it takes there
    EstimatorSettings s;
    s.precision = parse_precision(o.get("--precision", "auto"), "--precision");
    const Estimator est(o.get("--model"), s);
    std::printf("on %s, %s", est.device_name().c_str(), est.memory_report().c_str());
    return 0;
  }
  if (o.flag("--all")) {
    for (const std::string& device : device_summaries()) std::printf("%s\n", device.c_str());
    return 0;
  }
  std::printf("%s", selected_device_summary().c_str());
  return 0;
}

}  // namespace vkpose
