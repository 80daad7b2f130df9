// tools/bench: Google Benchmark main with a reporter that also prints, for every shape timed
// both on vkpose and on a CPU baseline in the same run, both times and their ratio.
// Benchmarks named "<function>/<shape>/vkpose" and "<function>/<shape>/<baseline>" pair up.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      // With --benchmark_repetitions the median aggregate is the number to report.
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if ((r.run_type != Run::RT_Iteration && !median) || r.error_occurred) continue;
      // "<function>/<shape>/<impl>[/min_time:...][/manual_time]", or a Name() of that form
      std::vector<std::string> parts;
      std::string name = r.benchmark_name();
      if (median) name = name.substr(0, name.rfind('_'));  // drop "_median"
      for (size_t at = 0, next; at <= name.size(); at = next + 1) {
        next = name.find('/', at);
        if (next == std::string::npos) next = name.size();
        parts.push_back(name.substr(at, next - at));
      }
      size_t impl = parts.size() >= 3 && parts[2].find(':') == std::string::npos && parts[2] != "manual_time" ? 2 : 1;
      if (parts.size() <= impl) continue;
      Entry& e = rows_[parts[impl - 1]][parts[impl]];
      if (e.from_median && !median) continue;
      e.from_median = median;
      e.ms = r.GetAdjustedRealTime() * (r.time_unit == benchmark::kMillisecond ? 1.0 : r.time_unit == benchmark::kMicrosecond ? 1e-3 : 1e-6);
      auto g = r.counters.find("GFLOP/s");
      e.gflops = g == r.counters.end() ? 0 : g->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-36s %-10s %12s %10s %12s %10s %9s\n", "shape", "baseline", "vkpose ms", "GFLOP/s", "baseline ms",
                "GFLOP/s", "speed");
    for (const auto& [shape, impls] : rows_) {
      auto vk = impls.find("vkpose");
      if (vk == impls.end()) continue;
      for (const auto& [impl, e] : impls) {
        if (impl == "vkpose") continue;
        std::printf("%-36s %-10s %12.2f %10.1f %12.2f %10.1f %8.2fx\n", shape.c_str(), impl.c_str(), vk->second.ms,
                    vk->second.gflops, e.ms, e.gflops, e.ms / vk->second.ms);
      }
    }
    std::printf("(speed = baseline time / vkpose time: above 1, vkpose is faster)\n");
  }

 private:
  struct Entry {
    double ms = 0, gflops = 0;
    bool from_median = false;
  };
  std::map<std::string, std::map<std::string, Entry>> rows_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
