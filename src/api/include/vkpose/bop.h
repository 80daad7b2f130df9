// Accuracy on a BOP-format dataset (https://bop.felk.cvut.cz): run an Estimator over its target
// images and write a BOP'19 results CSV, or score such a CSV against the ground truth. What
// `vkpose eval` and `vkpose score` print; a team measuring its own trained model calls it directly.
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <vkpose/vkpose.h>

namespace vkpose::bop {

// DIR/<targets>, DIR/<split>/<scene:06d>/{scene_gt,scene_gt_info,scene_camera}.json and depth/
// (rgb/ for colour models), DIR/<models>/obj_XXXXXX.ply with models_info.json.
struct Dataset {
  std::string dir;
  std::string split = "test";
  std::string targets = "test_targets_bop19.json";
  std::string models = "models_eval";
};

// The SwinDePose/PVN3D papers' metrics of one object: ADD, ADD-S (symmetric objects) and ADD(S)
// (ADD-S where the object is symmetric, else ADD), as the AUC up to 0.1 m (x100) and as the share
// of targets within 0.1 of the diameter (%), the highest-scored estimate per target.
struct ObjectAccuracy {
  int id = 0;
  int targets = 0;
  bool symmetric = false;
  double auc_add = 0, auc_adds = 0, auc_add_s = 0;
  double add_0p1d = 0, add_s_0p1d = 0;
};
struct Accuracy {
  std::vector<ObjectAccuracy> objects;  // by object id
  int targets = 0;
  double auc_add_s_pooled = 0;          // over all targets together
  double mean_auc_add_s = 0, mean_add_s_0p1d = 0;  // means over the objects
};

// bop_toolkit's recall at one threshold of one error type (n_top = inst_count, visib_gt_min = -1).
struct Recall {
  double threshold = 0, recall = 0;
  std::vector<std::pair<int, double>> objects;  // (object id, recall)
};
struct ErrorRecalls {
  std::string error;  // "mssd", "mspd", "add", "adi" or "ad"
  std::vector<Recall> thresholds;
  double average_recall = 0;  // AR: the mean over the thresholds
};
struct Scores {
  size_t estimates = 0, targets = 0;
  std::vector<int> object_ids;        // the dataset's models
  std::vector<ErrorRecalls> recalls;  // one per requested error type, in the order asked
  Accuracy accuracy;
};

// Scores `results_csv` (BOP'19: scene_id,im_id,obj_id,score,R,t,time; mm) for the error types
// named in `errors` (mssd, mspd, add, adi, ad). Throws naming the file, line or error type at fault.
Scores score(const Dataset& data, const std::string& results_csv,
             const std::vector<std::string>& errors = {"mssd", "mspd", "add", "adi", "ad"});

struct Run {
  size_t images = 0, estimates = 0;
  Accuracy accuracy;
};
// Runs `estimator` on every target image of the model's objects (the dataset's depth scale and
// intrinsics per image), writes the found poses to `results_csv` and scores them. `progress`
// (images done, images in all) is called after each image. Throws naming the image at fault; a
// dataset with no target of the model's objects is an error.
Run evaluate(Estimator& estimator, const Dataset& data, const std::string& results_csv,
             const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace vkpose::bop
