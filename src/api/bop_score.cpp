// vkpose::bop::score and the shared helpers of src/api/bop_internal.h, on the internal BOP
// readers (src/io/bop_*) and metrics (src/metrics/). No device: the sanitizer tree builds it.
#include "src/api/bop_internal.h"

#include "src/io/bop_results.h"
#include "src/metrics/bop_evaluation.h"

namespace vkpose::bop {

BopDatasetOptions options_of(const Dataset& d) {
  BopDatasetOptions o;
  o.split = d.split, o.targets = d.targets, o.models = d.models;
  return o;
}

Accuracy accuracy_of(const Pvn3dScores& s) {
  Accuracy a;
  for (const auto& [id, o] : s.per_object)
    a.objects.push_back({id, o.n, o.symmetric, o.auc_add, o.auc_adds, o.auc_add_s, o.acc_add_0p1d, o.acc_add_s_0p1d});
  a.targets = s.n;
  a.auc_add_s_pooled = s.auc_add_s_pooled;
  a.mean_auc_add_s = s.mean_over_objects_auc_add_s;
  a.mean_add_s_0p1d = s.mean_over_objects_acc_add_s_0p1d;
  return a;
}

Scores score(const Dataset& data, const std::string& results_csv, const std::vector<std::string>& errors) {
  std::vector<BopErrorType> types;
  for (const std::string& e : errors) types.push_back(parse_bop_error(e));  // before the slow reads
  const std::vector<BopEstimate> estimates = read_bop_results(results_csv);
  const BopDataset d = load_bop_dataset(data.dir, options_of(data));
  Scores out;
  out.estimates = estimates.size(), out.targets = d.targets.size();
  for (const auto& [id, vertices] : d.models) out.object_ids.push_back(id);
  for (BopErrorType t : types) {
    const BopScore s = score_bop(d, estimates, t);
    ErrorRecalls r{bop_error_name(t), {}, s.average_recall};
    for (const BopRecall& at : s.per_threshold)
      r.thresholds.push_back({at.threshold, at.recall, {at.obj_recalls.begin(), at.obj_recalls.end()}});
    out.recalls.push_back(std::move(r));
  }
  out.accuracy = accuracy_of(score_pvn3d(d, estimates));
  return out;
}

}  // namespace vkpose::bop
