// Where start-up time goes. Under VKPOSE_STARTUP_TRACE=1 a Context prints, when it is destroyed,
// a summary on stderr: the phases its users report (instance and device creation, the model
// file, the graph build, weight upload, recording, the release at the end), each with its wall
// time and the process's CPU time over it (all threads: on a shared machine the CPU time is the
// figure that stays comparable), pipelines (how many, how many distinct SPIR-V modules, time per
// shader), and each command list's first run against its later ones (the first pays the
// driver's remaining JIT and the first touch of its memory). VKPOSE_STARTUP_TRACE=2 also lists
// every pipeline with its specialization and time. Off, it costs one branch per event.
#pragma once
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "core/clock.h"

namespace vkpose {

struct PipelineDesc;

class StartupTrace {
 public:
  StartupTrace();  // reads VKPOSE_STARTUP_TRACE
  bool enabled() const { return level_ > 0; }

  // All thread-safe. `wall_ms` of a batch of pipelines created together is their elapsed
  // time; each pipeline's own time is summed per shader.
  void add_phase(const std::string& phase, double ms, double cpu_ms);
  void add_pipeline(const PipelineDesc& desc, double ms);
  void add_pipeline_batch(size_t created, double wall_ms);
  void add_run(const std::string& list, double ms);
  void add_note(const std::string& line);  // printed under the phases (e.g. the pipeline cache's state)

  std::string summary() const;

 private:
  struct Sum {
    int count = 0;
    double ms = 0;
    double cpu_ms = 0;  // phases only
  };
  struct Runs {
    double first_ms = -1, later_ms = 0;
    int later = 0;
  };
  int level_ = 0;
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, Sum>> phases_;  // in first-seen order
  std::map<std::string, Sum> per_shader_;             // every pipeline, by shader
  std::vector<std::string> pipeline_lines_;           // level 2
  std::vector<std::string> notes_;
  Sum batches_;                                       // parallel creations: count, wall ms
  size_t batched_pipelines_ = 0;
  std::vector<std::pair<std::string, Runs>> runs_;
};

// The process's CPU time, all threads together (CLOCK_PROCESS_CPUTIME_ID), in milliseconds.
double process_cpu_ms();

// Wall and process CPU time since construction (a phase timed before its trace exists reads
// them when it ends, and reports them once the trace is there).
struct PhaseClock {
  Clock::time_point wall0 = Clock::now();
  double cpu0 = process_cpu_ms();
  double wall_ms() const { return ms_since(wall0); }
  double cpu_ms() const { return process_cpu_ms() - cpu0; }
  void add_to(StartupTrace& trace, const std::string& phase) const {
    if (trace.enabled()) trace.add_phase(phase, wall_ms(), cpu_ms());
  }
};

// Adds the time from construction to destruction to a phase of `trace` (when enabled).
class TracePhase {
 public:
  TracePhase(StartupTrace& trace, std::string phase) : trace_(trace), phase_(std::move(phase)) {}
  ~TracePhase() { clock_.add_to(trace_, phase_); }
  TracePhase(const TracePhase&) = delete;
  TracePhase& operator=(const TracePhase&) = delete;

 private:
  StartupTrace& trace_;
  std::string phase_;
  PhaseClock clock_;
};

}  // namespace vkpose
