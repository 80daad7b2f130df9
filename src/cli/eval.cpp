// vkpose eval --model M.vkpw --bop DIR [--split test] [--targets test_targets_bop19.json]
//             [--models models_eval] [--out results.csv]
// Runs every target image of a BOP-format dataset for the model's objects (vkpose::bop::evaluate),
// writes a BOP'19 results CSV and prints ADD(S) accuracy at 0.1 d per object and the AUC up to
// 0.1 m (PVN3D style).
#include <cstdio>
#include <optional>

#include <vkpose/bop.h>
#include <vkpose/vkpose.h>

#include "src/cli/commands.h"
#include "src/cli/depth_frames.h"

namespace vkpose {

int cmd_eval(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--bop", "--split", "--targets", "--models", "--out", "--seed", "--device", "--precision", "--fit", "--crop", "--refine", "--windows", "--hypotheses", "--negatives", "--tuning"},
            {"--no-tuning"});
  o.require_distinct("--out", {"--model"});
  bop::Dataset data;
  data.dir = o.required("--bop");
  data.split = o.get("--split", data.split);
  data.targets = o.get("--targets", data.targets);
  data.models = o.get("--models", data.models);
  data.negatives = o.get("--negatives");
  const std::string out = o.get("--out", "results_" + data.split + ".csv");
  Estimator est(o.required("--model"), estimator_settings(o, false));
  std::optional<ProgressBar> bar;
  const bop::Run run = bop::evaluate(est, data, out, [&](size_t done, size_t total) {
    if (!bar) bar.emplace(total);
    bar->step();
  });
  bar.reset();  // ends its line before the table
  std::printf("wrote %zu estimates for %zu images to %s\n", run.estimates, run.images, out.c_str());
  std::printf("\n%-8s %6s %10s %14s %14s\n", "object", "n", "symmetric", "ADD(S)<0.1d %", "ADD(S) AUC");
  for (const bop::ObjectAccuracy& a : run.accuracy.objects)
    std::printf("%-8d %6d %10s %14.2f %14.2f\n", a.id, a.targets, a.symmetric ? "yes" : "no", a.add_s_0p1d, a.auc_add_s);
  std::printf("%-8s %6d %10s %14.2f %14.2f\n", "mean", run.accuracy.targets, "", run.accuracy.mean_add_s_0p1d,
              run.accuracy.mean_auc_add_s);
  std::printf("\n%-10s %14s %12s %16s %18s\n", "step", "ADD(S)<0.1d %", "ADD(S) AUC", "median rot. deg", "median trans. mm");
  for (const bop::StageAccuracy& s : run.stages)
    std::printf("%-10s %14.2f %12.2f %16.2f %18.2f\n", s.stage.c_str(), s.accuracy.mean_add_s_0p1d, s.accuracy.mean_auc_add_s,
                s.median_rotation_deg, s.median_translation_mm);
  if (run.negative_images)
    std::printf("\nfalse positives: %zu of %zu frames without the object (%.1f %%)\n", run.false_positives,
                run.negative_images, 100.0 * double(run.false_positives) / double(run.negative_images));
  std::printf("time per frame: mean %.0f ms, max %.0f ms\n", run.mean_ms, run.max_ms);
  return 0;
}

}  // namespace vkpose
