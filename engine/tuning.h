// Tuning by measurement. The tunable choices are per shape: the GEMM tile and read path
// (engine/ops/gemm.h, read_path.h), the window attention's queries per invocation
// (window_attention.h) and Winograd or direct for the 3x3 convolutions a build asks Winograd for
// (winograd.h). Their candidates come from one function per choice (gemm_tile_candidates,
// read_path_candidates, attention_query_candidates, conv3x3_winograd_candidates), which the
// parity tests run too. The tuner times each candidate on the problems a built graph recorded (collected
// by ProblemCollection, so the engine needs to know nothing of the model) and returns the winners;
// engine/tuning_file.h stores them keyed by device, driver, vector width, shader build, device
// profile and precision, and
// apply_tuning puts a matching file's choices into the context's kernel preferences, where the
// ops look a shape's choice up before the rule's.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/ops/gemm_kernel.h"
#include "engine/ops/window_attention.h"
#include "engine/ops/winograd.h"
#include "engine/tuning_file.h"

namespace vkpose {

// The key of this context's device and build, for networks built in `precision` (the caller's
// name for it).
TuningKey tuning_key(const DeviceCaps& caps, const std::string& precision);

// load_tuning for `caps`' key. A Used tuning with a choice that is not among this build's
// candidates for the shape on this device (a tile the workgroup limits refuse, a read path the
// device lacks, a tile of another build's list, a hand-edited file) is Stale: the rules and one
// warning, never a pipeline the tuner did not time.
LoadedTuning load_tuning_for(const DeviceCaps& caps, const std::string& precision, const std::string& path);
// Adds `choices` to the context's kernel preferences.
void apply_tuning(Context& ctx, const TunedChoices& choices);

// The tunable problems of everything built on `ctx` while it lives: graphs then note each GEMM
// and window attention they record and each Winograd 3x3 convolution they add
// (KernelPreferences::problem_log).
struct TunableProblems {
  std::map<GemmShape, GemmKernel> gemm;
  std::map<AttentionShape, AttentionProblem> attention;
  std::map<Conv3x3Shape, Conv3x3Problem> conv3x3;
  size_t size() const { return gemm.size() + attention.size() + conv3x3.size(); }
};
class ProblemCollection {
 public:
  explicit ProblemCollection(Context& ctx);
  ~ProblemCollection();
  ProblemCollection(const ProblemCollection&) = delete;
  ProblemCollection& operator=(const ProblemCollection&) = delete;
  const TunableProblems& problems() const { return problems_; }

 private:
  Context& ctx_;
  TunableProblems problems_;
};

// How many of `problems`' shapes have a choice in `choices`.
size_t tuned_shape_count(const TunableProblems& problems, const TunedChoices& choices);

struct TuneLimits {
  int repetitions = 3;     // timed runs per candidate after one warm-up run; the median counts
  // Per shape, the rule's first (0: all); a GEMM's other read paths are timed on its fastest tile
  // on top of these.
  int max_candidates = 0;
};

struct TunedShape {
  std::string shape;                        // "gemm 19200x96x384", "attention 60x80x96 heads 3 window 7"
  std::string default_choice, best_choice;  // the rule's and the fastest
  double default_ms = 0, best_ms = 0;       // median wall time of one run (submit and wait)
};

struct TuneResult {
  std::vector<TunedShape> shapes;
  // The shapes where a candidate beat the rule's choice by 10 % (less is within the timing noise
  // of a busy machine): that candidate. The other shapes keep following the rules.
  TunedChoices choices;
  size_t candidates = 0; // configurations timed
  // Candidates that failed to build or run ("<shape>: <choice>: <message>"), counted as
  // infinitely slow. The rule's own choice failing, or a lost device, ends the tuning instead.
  std::vector<std::string> failed;
};

// Times every candidate of every problem on real-size tensors of random values (and of the GEMMs
// of the direct convolutions that may replace Winograd ones, recorded here). `progress`
// (may be empty) is called after each candidate with (done, total). Throws when
// VKPOSE_GEMM_TILE forces the tiles.
TuneResult tune_problems(Context& ctx, const TunableProblems& problems, const TuneLimits& limits,
                         const std::function<void(size_t, size_t)>& progress);

}  // namespace vkpose
