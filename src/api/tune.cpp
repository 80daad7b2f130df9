#include <vkpose/tune.h>

#include <chrono>
#include <memory>

#include "core/error.h"
#include "src/api/estimator_impl.h"

namespace vkpose {

TuneReport tune_model(const std::string& model_path, const TuneSettings& s,
                      const std::function<void(size_t, size_t)>& progress) {
  if (s.repetitions < 1 || s.repetitions > 1000) throw Error("repetitions " + std::to_string(s.repetitions) + ": expected 1..1000");
  if (s.max_candidates < 0) throw Error("max_candidates must be >= 0");
  const auto start = std::chrono::steady_clock::now();
  auto weights = std::make_shared<const ModelWeights>(ModelWeights::load(model_path));
  EstimatorSettings es;
  es.device = s.device, es.validation = s.validation;
  Context context(context_options(es));
  TunableProblems problems;
  {
    ProblemCollection collection(context);
    EstimatorOptions eo;
    eo.precision = network_precision(s.precision);
    PoseEstimator network(context, weights, eo);  // built, compiled and released: only its shapes are kept
    problems = collection.problems();
  }
  TuneLimits limits;
  limits.repetitions = s.repetitions, limits.max_candidates = s.max_candidates;
  const TuneResult result = tune_problems(context, problems, limits, progress);
  TuneReport report;
  report.device = context.caps().name;
  report.driver = context.caps().driver_description();
  report.tuning_file = s.tuning_file.empty() ? default_tuning_path() : s.tuning_file;
  save_tuning(report.tuning_file, {tuning_key(context.caps(), precision_name(network_precision(s.precision))), result.choices});
  for (const TunedShape& t : result.shapes)
    report.shapes.push_back({t.shape, t.default_choice, t.best_choice, t.default_ms, t.best_ms});
  report.candidates = result.candidates;
  report.failed = result.failed;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace vkpose
