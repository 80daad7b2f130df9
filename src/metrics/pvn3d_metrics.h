// The accuracy metrics of the SwinDePose/PVN3D/FFB6D papers (official swin_de_pose/utils/basic_utils.py Basic_Utils.cal_add_cuda, cal_adds_cuda, cal_auc and VOCap):
//   ADD(S) accuracy: 100 · fraction of targets with ADD (ADD-S for symmetric objects) < 0.1·d
//   AUC: PVN3D's VOCap area under the accuracy-threshold curve up to 0.1 m, ×100, where the
//        accuracy values are float32 (np.cumsum(..., dtype=float32) / n) like the original.
#pragma once
#include <map>
#include <vector>

#include "src/io/bop_results.h"
#include "src/metrics/bop_evaluation.h"

namespace vkpose {

// Distances in metres; entries > max_dist (or inf) count as failures.
double vocap_auc(const std::vector<double>& distances_m, double max_dist_m = 0.1);

struct Pvn3dTarget {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double add_m = 0, adds_m = 0;  // +inf when the target has no estimate
};

struct Pvn3dObjectScores {
  int n = 0;
  bool symmetric = false;
  double auc_add = 0, auc_adds = 0, auc_add_s = 0;              // ×100
  double acc_add_0p1d = 0, acc_adds_0p1d = 0, acc_add_s_0p1d = 0;  // %
};

struct Pvn3dScores {
  std::vector<Pvn3dTarget> per_target;  // in the order of the targets file
  std::map<int, Pvn3dObjectScores> per_object;
  int n = 0;
  double auc_add_s_pooled = 0, mean_over_objects_auc_add_s = 0, mean_over_objects_acc_add_s_0p1d = 0;
};

// For each target (inst_count 1), the highest-scored estimate of that image and object (first on
// ties) against its GT, with all model vertices in metres; symmetric = the model has symmetries.
Pvn3dScores score_pvn3d(const BopDataset& data, const std::vector<BopEstimate>& estimates);

}  // namespace vkpose
