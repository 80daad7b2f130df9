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
  // Optional (evaluate): a JSON file {"scene_id", "im_ids": [...], "obj_id"} naming frames of the
  // split where that object is absent (weights_converter/training/make_testset.py --negatives); relative
  // paths are taken under `dir`.
  std::string negatives;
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

// The accuracy of one step of the estimator on the targets: "network" (the network's pose on the
// first window alone), "refined" (that pose after ICP alone), "verified" (the estimator's result:
// hypotheses, refinement, verification; only found poses count).
struct StageAccuracy {
  std::string stage;
  Accuracy accuracy;
  double median_rotation_deg = 0, median_translation_mm = 0;  // over the targets; a missing pose counts as infinite
};
struct Run {
  size_t images = 0, estimates = 0;
  Accuracy accuracy;                 // the estimator's result (= stages.back().accuracy)
  std::vector<StageAccuracy> stages;  // network, refined, verified
  size_t negative_images = 0, false_positives = 0;  // frames without the object in which it was found
  double mean_ms = 0, max_ms = 0;    // estimate() per image, wall clock
};
// Runs `estimator` on every target image of the model's objects (the dataset's depth scale and
// intrinsics per image), writes the found poses to `results_csv` and scores them. `progress`
// (images done, images in all) is called after each image. Throws naming the image at fault; a
// dataset with no target of the model's objects is an error. With `data.negatives`, its frames
// are run too and every found pose of the named object there is a false positive.
Run evaluate(Estimator& estimator, const Dataset& data, const std::string& results_csv,
             const std::function<void(size_t done, size_t total)>& progress = {});

}  // namespace vkpose::bop
