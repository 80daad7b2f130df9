#include "src/metrics/pvn3d_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "src/metrics/numpy_sum.h"
#include "src/metrics/pose_errors.h"

namespace vkpose {

double vocap_auc(const std::vector<double>& distances_m, double max_dist_m) {
  const size_t n = distances_m.size();
  if (n == 0) return 0;
  std::vector<double> d = distances_m;
  for (double& x : d)
    if (!(x <= max_dist_m)) x = std::numeric_limits<double>::infinity();
  std::sort(d.begin(), d.end());
  std::vector<double> rec{0.0}, prec{0.0};
  for (size_t k = 0; k < n && std::isfinite(d[k]); ++k) {
    rec.push_back(d[k]);
    prec.push_back(double(float(k + 1) / float(n)));
  }
  if (rec.size() == 1) return 0;
  rec.push_back(max_dist_m);
  prec.push_back(prec.back());
  for (size_t i = 1; i < prec.size(); ++i) prec[i] = std::max(prec[i], prec[i - 1]);
  std::vector<double> terms;
  for (size_t i = 1; i < rec.size(); ++i)
    if (rec[i] != rec[i - 1]) terms.push_back((rec[i] - rec[i - 1]) * prec[i]);
  return numpy_sum(terms) * 10 * 100;
}

Pvn3dScores score_pvn3d(const BopDataset& data, const std::vector<BopEstimate>& estimates) {
  std::map<std::tuple<int, int, int>, const BopEstimate*> best;
  for (const BopEstimate& e : estimates) {
    auto& b = best[{e.scene_id, e.im_id, e.obj_id}];
    if (!b || e.score > b->score) b = &e;
  }
  Pvn3dScores s;
  std::map<int, std::vector<double>> add, adds, add_s;
  std::vector<double> all_add_s;
  for (const BopTarget& t : data.targets) {
    Pvn3dTarget r{t.scene_id, t.im_id, t.obj_id, std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
    auto it = best.find({t.scene_id, t.im_id, t.obj_id});
    if (it != best.end()) {
      const std::vector<BopGt>& gts = data.scenes.at(t.scene_id).gt.at(t.im_id);
      auto g = std::find_if(gts.begin(), gts.end(), [&](const BopGt& x) { return x.obj_id == t.obj_id; });
      if (g == gts.end())
        throw Error("target scene " + std::to_string(t.scene_id) + " image " + std::to_string(t.im_id) + " object " +
                    std::to_string(t.obj_id) + " has no ground truth");
      std::vector<Eigen::Vector3d> pts = data.models.at(t.obj_id);
      for (auto& p : pts) p /= 1000.0;
      const RigidPose pe{it->second->R, it->second->t / 1000.0}, pg{g->R, g->t / 1000.0};
      r.add_m = add_error(pe, pg, pts);
      r.adds_m = adi_error(pe, pg, pts);
    }
    const BopModelInfo& info = data.models_info.at(t.obj_id);
    const bool sym = !info.symmetries_discrete.empty() || !info.symmetries_continuous.empty();
    add[t.obj_id].push_back(r.add_m);
    adds[t.obj_id].push_back(r.adds_m);
    add_s[t.obj_id].push_back(sym ? r.adds_m : r.add_m);
    all_add_s.push_back(sym ? r.adds_m : r.add_m);
    s.per_object[t.obj_id].symmetric = sym;
    s.per_target.push_back(r);
  }
  auto accuracy = [](const std::vector<double>& v, double th) {
    std::vector<double> ok;
    for (double x : v) ok.push_back(x < th ? 1.0 : 0.0);
    return 100.0 * numpy_mean(ok);
  };
  std::vector<double> aucs, accs;
  for (auto& [obj_id, o] : s.per_object) {
    const double th = data.models_info.at(obj_id).diameter / 1000.0 * 0.1;
    o.n = int(add[obj_id].size());
    o.auc_add = vocap_auc(add[obj_id]);
    o.auc_adds = vocap_auc(adds[obj_id]);
    o.auc_add_s = vocap_auc(add_s[obj_id]);
    o.acc_add_0p1d = accuracy(add[obj_id], th);
    o.acc_adds_0p1d = accuracy(adds[obj_id], th);
    o.acc_add_s_0p1d = accuracy(add_s[obj_id], th);
    aucs.push_back(o.auc_add_s);
    accs.push_back(o.acc_add_s_0p1d);
  }
  s.n = int(all_add_s.size());
  s.auc_add_s_pooled = vocap_auc(all_add_s);
  s.mean_over_objects_auc_add_s = aucs.empty() ? 0 : numpy_mean(aucs);
  s.mean_over_objects_acc_add_s_0p1d = accs.empty() ? 0 : numpy_mean(accs);
  return s;
}

}  // namespace vkpose
