// vkpose tune --model M.vkpw [--tuning FILE] [--device D] [--precision P] [--repetitions R] [--max-candidates C]
#include <unistd.h>

#include <cstdio>
#include <string>

#include <vkpose/tune.h>
#include <vkpose/vkpose.h>

#include "src/cli/commands.h"
#include "src/cli/options.h"

namespace vkpose {
namespace {

// A bar redrawn in place on a terminal; elsewhere (logs, CI) a line at every tenth.
void show_progress(size_t done, size_t total) {
  if (isatty(STDERR_FILENO)) {
    const int width = 30, filled = int(width * done / total);
    std::fprintf(stderr, "\r[%s%s] %zu/%zu candidates", std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(width - filled), '.').c_str(), done, total);
    if (done == total) std::fputc('\n', stderr);
  } else if (done == total || done * 10 / total != (done - 1) * 10 / total) {
    std::fprintf(stderr, "vkpose tune: %zu of %zu candidates timed\n", done, total);
  }
  std::fflush(stderr);
}

}  // namespace

int cmd_tune(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--tuning", "--device", "--precision", "--repetitions", "--max-candidates"});
  TuneSettings s;
  s.device = o.get("--device");
  s.precision = parse_precision(o.get("--precision", "auto"), "--precision");
  s.tuning_file = o.get("--tuning");
  s.repetitions = int(o.integer("--repetitions", 3, 1, 1000));
  s.max_candidates = int(o.integer("--max-candidates", 0, 0, 1000));
  const TuneReport r = tune_model(o.required("--model"), s, show_progress);
  std::printf("%s, driver %s\n", r.device.c_str(), r.driver.c_str());
  std::printf("%-44s %-28s %-28s %9s %9s %8s\n", "shape", "default", "best", "default", "best", "speed-up");
  double default_ms = 0, best_ms = 0;
  for (const TunedShapeRow& row : r.shapes) {
    std::printf("%-44s %-28s %-28s %7.3fms %7.3fms %7.2fx\n", row.shape.c_str(), row.default_choice.c_str(),
                row.best_choice.c_str(), row.default_ms, row.best_ms, row.default_ms / row.best_ms);
    default_ms += row.default_ms, best_ms += row.best_ms;
  }
  std::printf("total: %zu shapes, %.3f ms with the rules, %.3f ms tuned (%.2fx); %zu candidates timed in %.1f s\n",
              r.shapes.size(), default_ms, best_ms, best_ms > 0 ? default_ms / best_ms : 1.0, r.candidates, r.seconds);
  for (const std::string& f : r.failed) std::printf("failed (counted as slowest): %s\n", f.c_str());
  std::printf("tuning written to %s\n", r.tuning_file.c_str());
  return 0;
}

}  // namespace vkpose
