#include "src/cli/score.h"

#include <cstdio>
#include <sstream>

#include <vkpose/bop.h>

#include "src/cli/options.h"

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
  bop::Dataset data;
  data.dir = opt.required("--bop");
  const std::string results = opt.required("--results");
  data.split = opt.get("--split", data.split);
  data.targets = opt.get("--targets", data.targets);
  data.models = opt.get("--models", data.models);
  const bop::Scores s = bop::score(data, results, split_commas(opt.get("--errors", "mssd,mspd,add,adi,ad")));
  if (s.estimates == 0)
    std::fprintf(stderr, "vkpose score: warning: %s holds no estimates; every target scores 0\n", results.c_str());
  std::printf("%s: %zu estimates, %zu targets, %zu objects\n", results.c_str(), s.estimates, s.targets,
              s.object_ids.size());

  std::printf("\nBOP recall (bop_toolkit; n_top = inst_count, visib_gt_min = -1)\n%-6s %-9s", "error", "threshold");
  for (int id : s.object_ids) std::printf(" %7d", id);
  std::printf(" %9s\n", "all");
  for (const bop::ErrorRecalls& e : s.recalls) {
    for (const bop::Recall& r : e.thresholds) {
      std::printf("%-6s %-9g", e.error.c_str(), r.threshold);
      for (const auto& [obj_id, recall] : r.objects) std::printf(" %7.4f", recall);
      std::printf(" %9.6f\n", r.recall);
    }
    if (e.thresholds.size() > 1) std::printf("AR_%s = %.17g\n", e.error.c_str(), e.average_recall);
  }

  const bop::Accuracy& p = s.accuracy;
  std::printf("\nPVN3D-style (top-score estimate per target, models in m; ADD-S for symmetric objects)\n");
  std::printf("%-7s %5s %4s %9s %9s %9s %12s %12s\n", "object", "n", "sym", "AUC ADD", "AUC ADD-S", "AUC ADD(S)",
              "ADD<0.1d %", "ADD(S)<0.1d %");
  for (const bop::ObjectAccuracy& a : p.objects)
    std::printf("%-7d %5d %4s %9.3f %9.3f %9.3f %12.3f %12.3f\n", a.id, a.targets, a.symmetric ? "yes" : "no",
                a.auc_add, a.auc_adds, a.auc_add_s, a.add_0p1d, a.add_s_0p1d);
  std::printf("all     %5d      ADD(S) AUC pooled %.4f, mean over objects: AUC %.4f, ADD(S)<0.1d %.4f %%\n", p.targets,
              p.auc_add_s_pooled, p.mean_auc_add_s, p.mean_add_s_0p1d);
  return 0;
}

}  // namespace vkpose
