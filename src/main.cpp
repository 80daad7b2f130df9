// The vkpose command line.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "engine/device.h"
#include "src/cli/commands.h"
#include "src/cli/score.h"

namespace {

const char* kUsage =
    "usage: vkpose <command> [options]\n"
    "  estimate --model M.vkpw --depth D.png --camera K.json|fx,fy,cx,cy [--depth-scale MM_PER_UNIT]\n"
    "           [--seed S] [--overlay out.png [--mesh M.ply] [--gt scene_gt.json]] [--timings]\n"
    "                  poses of the model's objects in one depth frame, as JSON on stdout\n"
    "  eval --model M.vkpw --bop DIR [--split test] [--targets F.json] [--models models_eval] [--out R.csv]\n"
    "                  a BOP dataset: results CSV + ADD(S) accuracy and AUC per object\n"
    "  score --bop DIR --results R.csv [--split test] [--targets F.json] [--models models_eval]\n"
    "                  BOP'19 (MSSD, MSPD, ADD, ADD-S, AR) and PVN3D-style scores of a results CSV\n"
    "  bench --model M.vkpw --depth D.png --camera K [--frames K]\n"
    "                  frames per second and per-stage times\n"
    "  dump --model M.vkpw --depth D.png --camera K --choose choose.bin --out dump.safetensors\n"
    "                  every intermediate of one frame (for weights_converter/verify.py)\n"
    "  info [--all] [--model M.vkpw]\n"
    "                  the Vulkan device vkpose would use (--all: every device), a weights file\n"
    "environment: VKPOSE_DEVICE=<index|name substring>, VKPOSE_VALIDATION=1, VKPOSE_NO_PIPELINE_CACHE=1\n";

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>&);
};
const Command kCommands[] = {{"estimate", vkpose::cmd_estimate}, {"eval", vkpose::cmd_eval},
                             {"score", vkpose::cmd_score},       {"bench", vkpose::cmd_bench},
                             {"dump", vkpose::cmd_dump},         {"info", vkpose::cmd_info}};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const Command& c : kCommands) {
    if (name != c.name) continue;
    int rc;
    try {
      rc = c.run(args);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vkpose %s: error: %s\n", c.name, e.what());
      rc = 1;
    }
    // Under VKPOSE_VALIDATION=1 any validation message (printed above) fails the run.
    if (rc == 0 && vkpose::Context::unclaimed_validation_messages() > 0) {
      std::fprintf(stderr, "vkpose %s: error: the Vulkan validation layer reported %d message(s)\n", c.name,
                   vkpose::Context::unclaimed_validation_messages());
      rc = 3;
    }
    return rc;
  }
  std::fprintf(stderr, "vkpose: unknown command '%s'\n%s", name.c_str(), kUsage);
  return 2;
}
