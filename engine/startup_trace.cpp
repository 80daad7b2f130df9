#include "engine/startup_trace.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "engine/pipeline_desc.h"

namespace vkpose {
namespace {
// Static initialisation of the engine: the closest this library gets to the process start.
const Clock::time_point g_loaded = Clock::now();

std::string ms(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.0f ms", v);
  return s;
}
}  // namespace

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

StartupTrace::StartupTrace() {
  if (const char* env = std::getenv("VKPOSE_STARTUP_TRACE")) level_ = std::atoi(env);
}

void StartupTrace::add_phase(const std::string& phase, double t, double cpu) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(phases_.begin(), phases_.end(), [&](const auto& p) { return p.first == phase; });
  if (it == phases_.end()) it = phases_.insert(phases_.end(), {phase, {}});
  ++it->second.count;
  it->second.ms += t;
  it->second.cpu_ms += cpu;
}

void StartupTrace::add_pipeline(const PipelineDesc& desc, double t) {
  std::lock_guard<std::mutex> lock(mutex_);
  Sum& s = per_shader_[desc.shader];
  ++s.count;
  s.ms += t;
  if (level_ >= 2) {
    std::string line = "    " + desc.shader + " {";
    for (size_t i = 0; i < desc.spec.size(); ++i) line += (i ? "," : "") + std::to_string(desc.spec[i]);
    pipeline_lines_.push_back(line + "} " + ms(t));
  }
}

void StartupTrace::add_pipeline_batch(size_t created, double wall_ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++batches_.count;
  batches_.ms += wall_ms;
  batched_pipelines_ += created;
}

void StartupTrace::add_run(const std::string& list, double t) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(runs_.begin(), runs_.end(), [&](const auto& r) { return r.first == list; });
  if (it == runs_.end()) {
    runs_.push_back({list, {t, 0, 0}});
    return;
  }
  it->second.later_ms += t;
  ++it->second.later;
}

void StartupTrace::add_note(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  notes_.push_back(line);
}

std::string StartupTrace::summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out = "vkpose startup trace (" + ms(ms_since(g_loaded)) + " since the engine was loaded, process CPU " +
                    ms(process_cpu_ms()) + "):\n";
  for (const auto& [name, s] : phases_)
    out += "  " + name + " " + ms(s.ms) + " (CPU " + ms(s.cpu_ms) + (s.count > 1 ? ", " + std::to_string(s.count) + "x" : "") + ")\n";
  for (const std::string& n : notes_) out += "  " + n + "\n";
  int pipelines = 0;
  double total = 0;
  for (const auto& [shader, s] : per_shader_) pipelines += s.count, total += s.ms;
  out += "  pipelines: " + std::to_string(pipelines) + " created from " + std::to_string(per_shader_.size()) +
         " SPIR-V modules (" + std::to_string(pipelines - int(per_shader_.size())) + " specialization variants), " +
         ms(total) + " summed";
  if (batches_.count)
    out += "; " + std::to_string(batched_pipelines_) + " of them in " + std::to_string(batches_.count) +
           " parallel batches, " + ms(batches_.ms) + " wall";
  out += "\n";
  std::vector<std::pair<std::string, Sum>> shaders(per_shader_.begin(), per_shader_.end());
  std::stable_sort(shaders.begin(), shaders.end(), [](const auto& a, const auto& b) { return a.second.ms > b.second.ms; });
  for (const auto& [shader, s] : shaders)
    out += "    " + shader + ": " + std::to_string(s.count) + " x, " + ms(s.ms) + " (" + ms(s.ms / s.count) + " each)\n";
  for (const std::string& l : pipeline_lines_) out += l + "\n";
  for (const auto& [list, r] : runs_) {
    out += "  run '" + list + "': first " + ms(r.first_ms);
    if (r.later) out += ", later " + ms(r.later_ms / r.later) + " on average over " + std::to_string(r.later);
    out += "\n";
  }
  return out;
}

}  // namespace vkpose
