#include "src/cli/score.h"

#include <cstdio>
#include <sstream>

#include "engine/error.h"
#include "src/cli/options.h"
#include "src/io/bop_results.h"
#include "src/metrics/bop_evaluation.h"
#include "src/metrics/pvn3d_metrics.h"

namespace vkpose {
namespace {

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int cmd_score(const std::vector<std::string>& args) {
  const Options opt(args, {"--bop", "--results", "--split", "--targets", "--models", "--errors"});
  const std::string bop = opt.required("--bop"), results = opt.required("--results");
  const std::string errors = opt.get("--errors", "mssd,mspd,add,adi,ad");
  BopDatasetOptions o;
  o.split = opt.get("--split", o.split);
  o.targets = opt.get("--targets", o.targets);
  o.models = opt.get("--models", o.models);
  std::vector<BopErrorType> types;
  for (const std::string& e : split_commas(errors)) types.push_back(parse_bop_error(e));

  const std::vector<BopEstimate> estimates = read_bop_results(results);
  if (estimates.empty())
    std::fprintf(stderr, "vkpose score: warning: %s holds no estimates; every target scores 0\n", results.c_str());
  const BopDataset data = load_bop_dataset(bop, o);
  std::printf("%s: %zu estimates, %zu targets, %zu objects\n", results.c_str(), estimates.size(), data.targets.size(),
              data.models.size());

  std::printf("\nBOP recall (bop_toolkit; n_top = inst_count, visib_gt_min = -1)\n%-6s %-9s", "error", "threshold");
  for (const auto& [obj_id, m] : data.models) std::printf(" %7d", obj_id);
  std::printf(" %9s\n", "all");
  for (BopErrorType t : types) {
    const BopScore s = score_bop(data, estimates, t);
    for (const BopRecall& r : s.per_threshold) {
      std::printf("%-6s %-9g", bop_error_name(t), r.threshold);
      for (const auto& [obj_id, rec] : r.obj_recalls) std::printf(" %7.4f", rec);
      std::printf(" %9.6f\n", r.recall);
    }
    if (s.per_threshold.size() > 1) std::printf("AR_%s = %.17g\n", bop_error_name(t), s.average_recall);
  }

  const Pvn3dScores p = score_pvn3d(data, estimates);
  std::printf("\nPVN3D-style (top-score estimate per target, models in m; ADD-S for symmetric objects)\n");
  std::printf("%-7s %5s %4s %9s %9s %9s %12s %12s\n", "object", "n", "sym", "AUC ADD", "AUC ADD-S", "AUC ADD(S)",
              "ADD<0.1d %", "ADD(S)<0.1d %");
  for (const auto& [obj_id, o2] : p.per_object)
    std::printf("%-7d %5d %4s %9.3f %9.3f %9.3f %12.3f %12.3f\n", obj_id, o2.n, o2.symmetric ? "yes" : "no",
                o2.auc_add, o2.auc_adds, o2.auc_add_s, o2.acc_add_0p1d, o2.acc_add_s_0p1d);
  std::printf("all     %5d      ADD(S) AUC pooled %.4f, mean over objects: AUC %.4f, ADD(S)<0.1d %.4f %%\n", p.n,
              p.auc_add_s_pooled, p.mean_over_objects_auc_add_s, p.mean_over_objects_acc_add_s_0p1d);
  return 0;
}

}  // namespace vkpose
