#include "src/pipeline/stage_times.h"

#include <cstdio>

namespace vkpose {

std::string StageTimes::table() const {
  std::string out = windows == 1 ? "" : "network windows: " + std::to_string(windows) + " (GPU stages summed)\n";
  char line[128];
  auto row = [&](const char* name, double ms, const char* where) {
    std::snprintf(line, sizeof line, "%-34s %10.2f ms  %s\n", name, ms, where);
    out += line;
  };
  row("preprocessing: proposals, fill, sampling", fill_and_select, "CPU");
  row("preprocessing: normals, angles, KNN", preprocess, "GPU");
  row("image branch (Swin-T + UPerHead)", image_branch, "GPU");
  row("point branch (RandLA-Net)", point_branch, "GPU");
  row("fusion + heads", heads, "GPU");
  row("GPU submission, wall clock", upload_run_readback, "CPU+GPU");
  row("voting (MeanShift)", voting, "CPU");
  row("keypoint fit", fit, "CPU");
  row("hypotheses, ICP, verification", refine_verify, "CPU");
  row("total, wall clock", total, "");
  return out;
}

void add_gpu_stage_times(const Program& program, const SwinDePoseStages& stages, StageTimes& times) {
  times.preprocess += program.scope_ms(stages.preprocess);
  times.image_branch += program.scope_ms(stages.image_branch);
  times.point_branch += program.scope_ms(stages.point_branch);
  times.heads += program.scope_ms(stages.heads);
}

}  // namespace vkpose
