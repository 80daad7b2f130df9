// BOP'19 6D localisation scoring as bop_toolkit computes it (scripts/eval_calc_errors.py +
// eval_calc_scores.py + eval_bop19_pose.py, commit cea62d6), for the error types that need no
// depth images: MSSD, MSPD, ADD, ADI (ADD-S) and AD (ADI for symmetric objects, ADD otherwise).
//   errors:   per target image and object, the inst_count highest-scored estimates (n_top = -1)
//             against every GT instance of that object; ADD/ADI/AD/MSSD are +inf when the GT and
//             estimated centres are ≥ one diameter apart (bop_toolkit's early exit)
//   matching: per image and object, estimates in decreasing score greedily take the unmatched
//             valid GT with the lowest error below the threshold (errors normalised by the
//             diameter, MSPD by 640 / image width)
//   recall:   true positives / targets; AR = mean recall over the thresholds.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "src/io/bop_dataset.h"
#include "src/io/bop_results.h"
#include "src/metrics/pose_errors.h"

namespace vkpose {

struct BopScene {
  std::map<int, std::vector<BopGt>> gt;
  std::map<int, BopCamera> camera;
  std::map<int, std::vector<double>> visib_fract;
};

struct BopDataset {
  std::vector<BopTarget> targets;
  std::map<int, BopScene> scenes;                       // by scene id (only scenes with targets)
  std::map<int, BopModelInfo> models_info;              // by object id
  std::map<int, std::vector<Eigen::Vector3d>> models;   // vertices (mm) by object id
  std::map<int, std::vector<BopSymmetry>> symmetries;   // by object id
  int image_width = 640;
};

struct BopDatasetOptions {
  std::string split = "test";
  std::string targets = "test_targets_bop19.json";
  std::string models = "models_eval";  // folder with obj_XXXXXX.ply and models_info.json
  double max_sym_disc_step = 0.01;
};

// Reads DIR/<targets>, DIR/<split>/<scene:06d>/scene_{gt,gt_info,camera}.json, the models and
// models_info, and the image width from DIR/camera.json when present (else 640).
BopDataset load_bop_dataset(const std::string& dir, const BopDatasetOptions& options = {});

enum class BopErrorType { MSSD, MSPD, ADD, ADI, AD };
const char* bop_error_name(BopErrorType t);
BopErrorType parse_bop_error(const std::string& name);  // "mssd", "mspd", "add", "adi", "ad"
// bop_toolkit's thresholds: MSSD 0.05..0.5·d, MSPD 5..50 px, ADD/ADI/AD 0.1·d.
std::vector<double> bop_thresholds(BopErrorType t);

struct BopEstimateErrors {
  int scene_id = 0, im_id = 0, obj_id = 0, est_id = 0;  // est_id: index among the file's estimates of this image+object
  double score = 0;
  std::map<int, double> errors;  // gt_id -> error (mm, or px for MSPD), not normalised
};

std::vector<BopEstimateErrors> calc_bop_errors(const BopDataset& data, const std::vector<BopEstimate>& estimates,
                                               BopErrorType type);

struct BopRecall {
  double threshold = 0, recall = 0;
  std::map<int, double> obj_recalls;
  int tp_count = 0, targets_count = 0, gt_count = 0;
};

BopRecall calc_bop_recall(const BopDataset& data, const std::vector<BopEstimateErrors>& errors, BopErrorType type,
                          double threshold);

struct BopScore {
  BopErrorType type = BopErrorType::MSSD;
  std::vector<BopRecall> per_threshold;
  double average_recall = 0;
};

BopScore score_bop(const BopDataset& data, const std::vector<BopEstimate>& estimates, BopErrorType type);
// The same from errors already computed by calc_bop_errors.
BopScore score_bop_errors(const BopDataset& data, const std::vector<BopEstimateErrors>& errors, BopErrorType type);

}  // namespace vkpose
