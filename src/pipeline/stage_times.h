// Milliseconds per stage of a frame, and the table `vkpose estimate --timings` prints.
#pragma once
#include <string>

#include "engine/graph.h"
#include "models/swindepose.h"

namespace vkpose {

// GPU stages come from timestamps (when profiling).
struct StageTimes {
  double fill_and_select = 0;  // CPU
  double upload_run_readback = 0;  // wall clock around the GPU submission
  double preprocess = 0, image_branch = 0, point_branch = 0, heads = 0;  // GPU
  double voting = 0, fit = 0;  // CPU
  double refine_verify = 0;    // CPU: hypotheses, ICP, verification
  int windows = 1;             // network runs (the GPU stages are their sums)
  double total = 0;
  std::string table() const;
};

// Adds the last run's time of each of the network's stages (their graph scopes) to `times`.
void add_gpu_stage_times(const Program& program, const SwinDePoseStages& stages, StageTimes& times);

}  // namespace vkpose
