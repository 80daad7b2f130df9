// tools/bench: Google Benchmark main with a reporter that also prints, for every shape timed
// both on vkpose and on a CPU baseline in the same run, the GFLOP/s of each and their ratio.
// Benchmarks named "<shape>/vkpose" and "<shape>/<baseline>" are paired by <shape>.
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
      if (r.run_type != Run::RT_Iteration && r.aggregate_name != "median") continue;
      auto it = r.counters.find("GFLOP/s");
      if (it == r.counters.end()) continue;
      // "<function>/<shape>/<impl>[/min_time:...][/manual_time]"
      std::vector<std::string> parts;
      std::string name = r.benchmark_name();
      for (size_t at = 0, next; at <= name.size(); at = next + 1) {
        next = name.find('/', at);
        if (next == std::string::npos) next = name.size();
        parts.push_back(name.substr(at, next - at));
      }
      if (parts.size() < 3) continue;
      rows_[parts[1]][parts[2]] = it->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-40s %12s %12s %8s\n", "shape", "vkpose", "baseline", "ratio");
    for (const auto& [shape, impls] : rows_) {
      auto vk = impls.find("vkpose");
      for (const auto& [impl, gflops] : impls) {
        if (impl == "vkpose") continue;
        if (vk == impls.end()) continue;
        std::printf("%-40s %9.1f GF %6.1f GF %7.2fx  (%s)\n", shape.c_str(), vk->second, gflops, vk->second / gflops,
                    impl.c_str());
      }
    }
  }

 private:
  std::map<std::string, std::map<std::string, double>> rows_;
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
