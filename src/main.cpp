// The vkpose command line.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <vkpose/diagnostics.h>

#include "src/cli/commands.h"
#include "src/cli/score.h"

namespace {

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>&);
  const char* usage;  // options and what the command does
};
const Command kCommands[] = {
    {"estimate", vkpose::cmd_estimate,
     "--model M.vkpw --depth D.png|DIR [--depth ...] --camera K.json|fx,fy,cx,cy [--depth-scale MM_PER_UNIT]\n"
     "           [--color C.png|DIR [--color ...]] [--seed S] [--device D] [--precision auto|fp32|fp16]\n"
     "           [--fit auto|resize|crop [--crop X,Y]] [--refine icp|none] [--windows N] [--hypotheses N]\n"
     "           [--overlay out.png [--mesh M.ply] [--gt scene_gt.json]] [--timings] [--tuning FILE | --no-tuning]\n"
     "                  poses of the model's objects in one depth frame, as JSON on stdout; several frames\n"
     "                  (--depth repeated, or a directory's *.png in name order): one JSON line per frame;\n"
     "                  colour models: one --color image per depth frame, in the same order.\n"
     "                  --fit auto: a model trained on windows of a larger camera frame searches the frame\n"
     "                  (at its trained focal length; object proposals choose up to --windows windows);\n"
     "                  other models: the frame resized to cover the input and centre-cropped (--fit resize);\n"
     "                  --fit crop: one window, centred or at --crop X,Y, without resizing.\n"
     "                  --refine icp (default, where the model carries surfaces): each network pose and\n"
     "                  --hypotheses turns of it about the object's up axis refined by ICP, the best verified\n"
     "                  against the depth; found only when the verification passes (score = its agreement)\n"},
    {"eval", vkpose::cmd_eval,
     "--model M.vkpw --bop DIR [--split test] [--targets F.json] [--models models_eval] [--out R.csv] [--seed S]\n"
     "           [--device D] [--precision auto|fp32|fp16] [--fit auto|resize|crop [--crop X,Y]] [--refine icp|none]\n"
     "           [--windows N] [--hypotheses N] [--negatives F.json] [--tuning FILE | --no-tuning]\n"
     "                  a BOP dataset: results CSV + ADD(S) accuracy and AUC per object (colour models: rgb/)\n"
     "                  for the network alone, after refinement and after verification; with negatives.json\n"
     "                  (make_testset.py --negatives): the false-positive rate on frames without the object\n"},
    {"score", vkpose::cmd_score,
     "--bop DIR --results R.csv [--split test] [--targets F.json] [--models models_eval] [--errors mssd,mspd,add,adi,ad]\n"
     "                  BOP'19 (MSSD, MSPD, ADD, ADD-S, AR) and PVN3D-style scores of a results CSV\n"},
    {"bench", vkpose::cmd_bench,
     "--model M.vkpw --depth D.png --camera K [--depth-scale MM_PER_UNIT] [--color C.png] [--frames K] [--device D]\n"
     "           [--precision auto|fp32|fp16] [--compare-pytorch CHECKPOINT [--python P] [--pytorch-script bench_reference.py]]\n"
     "           [--soak N [--soak-warmup W] [--max-growth-mib X]] [--tuning FILE | --no-tuning]\n"
     "                  start-up and first frame, frames per second one frame after another and overlapped,\n"
     "                  per-stage times; --compare-pytorch: the PyTorch reference's forward pass on the same\n"
     "                  frame (the checkpoint M was converted from) and the ratio; --soak: N frames streamed,\n"
     "                  frame period p50/p99/max, RSS and device memory and their growth after W frames\n"
     "                  (default 100; exit 1 when either grew more than X MiB); says whether a tuning was used\n"},
    {"tune", vkpose::cmd_tune,
     "--model M.vkpw [--tuning FILE] [--device D] [--precision auto|fp32|fp16] [--repetitions R] [--max-candidates C]\n"
     "                  times the candidate kernel configurations (GEMM tiles and read paths, window attention\n"
     "                  variants, Winograd or direct 3x3) of each distinct shape of the model's network on the device and stores the\n"
     "                  fastest in the tuning file (default $XDG_CACHE_HOME/vkpose/tuning.json), which estimate,\n"
     "                  bench and eval then use on this device, driver and build; prints shape, default, best,\n"
     "                  speed-up. R timed runs per candidate (default 3), at most C tiles or variants a shape\n"},
    {"dump", vkpose::cmd_dump,
     "--model M.vkpw --depth D.png --camera K [--depth-scale MM_PER_UNIT] [--color C.png] [--seed S]\n"
     "           [--choose choose.bin] [--indices I.safetensors] [--precision fp32|fp16|auto] --out dump.safetensors\n"
     "                  every intermediate of one frame (for weights_converter/verification/verify.py; default fp32)\n"},
    {"info", vkpose::cmd_info,
     "[--all] [--profiles] [--model M.vkpw [--verify] [--memory [--precision auto|fp32|fp16]]]\n"
     "                  the Vulkan device vkpose would use (--all: every device; --profiles: the\n"
     "                  device profiles, one a line), a weights file (--verify: its data checksum; --memory:\n"
     "                  built on the device, its device memory, staging and process peak memory)\n"},
};
const char* kEnvironment =
    "environment: VKPOSE_DEVICE=<index|name substring>, VKPOSE_VALIDATION=1, VKPOSE_NO_PIPELINE_CACHE=1,\n"
    "             VKPOSE_DEVICE_PROFILE=<name from `vkpose info --profiles`>, VKPOSE_DEVICE_MEMORY_MIB=<budget>\n";

std::string usage() {
  std::string u = "usage: vkpose <command> [options]\n";
  for (const Command& c : kCommands) u += std::string("  ") + c.name + " " + c.usage;
  return u + kEnvironment;
}

bool asks_for_help(const std::vector<std::string>& args) {
  for (const std::string& a : args)
    if (a == "--help" || a == "-h") return true;
  return false;
}

// Everything printed must have reached stdout: a full disk or a closed stdout is an error.
bool stdout_written() { return std::fflush(stdout) == 0 && !std::ferror(stdout); }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(usage().c_str(), argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : stdout_written() ? 0 : 1;
  }
  const std::string name = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const Command& c : kCommands) {
    if (name != c.name) continue;
    if (asks_for_help(args)) {
      std::printf("usage: vkpose %s %s%s", c.name, c.usage, kEnvironment);
      return stdout_written() ? 0 : 1;
    }
    int rc;
    try {
      rc = c.run(args);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vkpose %s: error: %s\n", c.name, e.what());
      rc = 1;
    }
    if (!stdout_written() && rc == 0) {
      std::fprintf(stderr, "vkpose %s: error: cannot write the output to stdout (%s)\n", c.name, std::strerror(errno));
      rc = 1;
    }
    // Under VKPOSE_VALIDATION=1 any validation message (printed above) fails the run.
    if (rc == 0 && vkpose::validation_message_count() > 0) {
      std::fprintf(stderr, "vkpose %s: error: the Vulkan validation layer reported %d message(s)\n", c.name,
                   vkpose::validation_message_count());
      rc = 3;
    }
    return rc;
  }
  std::fprintf(stderr, "vkpose: unknown command '%s'\n%s", name.c_str(), usage().c_str());
  return 2;
}
