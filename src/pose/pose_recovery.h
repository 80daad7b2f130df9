// From the three network heads to one pose per object (official
// swin_de_pose/utils/pvn3d_eval_utils_kpls.py::cal_frame_poses_lm and ::cal_frame_poses):
//   label   = argmax of the segmentation logits (first class on ties)
//   votes   = point − predicted offset (the heads predict point − centre / point − keypoint)
//   centre  = MeanShift mode of the object's centre votes; its inliers select the points whose
//             keypoint votes are used; keypoint k = MeanShift mode of those votes
//   pose    = Kabsch fit of the object's 8 keypoints + centre onto the 9 voted points
// An object with no segmented points, or whose votes or fit are not finite (NaN/inf never
// reach a found pose), gets the identity pose, found = false and the reason.
//
// HeadOutputs layout (channels-last, float32, row-major, as the GPU heads produce [N, C]):
//   points     [N, 3]            x, y, z in metres (camera frame, the sampled cloud `cld_xyz0`)
//   seg_logits [N, n_classes]    class 0 = background
//   ctr_ofs    [N, 3]            point − centre
//   kp_ofs     [N, n_kps·3]      point − keypoint; element n·(n_kps·3) + k·3 + xyz
// (The PyTorch golden tensors are [1,n_cls,N], [1,1,N,3] and [1,n_kps,N,3]; from_torch_layout
// converts them.)
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/model_config.h"
#include "core/worker_pool.h"

namespace vkpose {

struct HeadOutputs {
  int n_points = 0, n_classes = 0, n_kps = 0;
  std::vector<float> points, seg_logits, ctr_ofs, kp_ofs;

  // Throws naming the tensor whose size does not match, or that holds a NaN/infinity.
  void validate() const;
  // From the reference layouts: seg [n_cls, N], ctr [N, 3], kp [n_kps, N, 3] (batch dims dropped).
  static HeadOutputs from_torch_layout(std::vector<float> points, const std::vector<float>& seg_cn,
                                       std::vector<float> ctr_n3, const std::vector<float>& kp_kn3, int n_points,
                                       int n_classes, int n_kps);
};

// Where recover_poses spends its time (accumulated when PoseOptions::timings is set).
struct PoseTimings {
  double voting_ms = 0;  // MeanShift of the centre and keypoint votes (and the YCB refinement)
  double fit_ms = 0;     // least-squares keypoint fit
};

struct PoseOptions {
  PoseTimings* timings = nullptr;
  // The keypoints' mean shifts (independent, each exactly the serial one) shared out to these
  // workers; null: one after another on the calling thread.
  WorkerPool* workers = nullptr;
  float bandwidth = 0.04f;  // MeanShift bandwidth, metres (config meanshift_bw)
  int max_iter = 300;       // config meanshift_max_iter (at most max_iter + 1 iterations)
  // false: LineMod path, one pose per entry of `objects` (its class_index), found or not.
  // true:  YCB path, a pose for every predicted class > 0 that has an entry in `objects`, in
  //        ascending class order, after the centre-cluster mask refinement (needs radius).
  bool multi_object = false;
  bool centre_cluster_filter = true;  // YCB: official use_ctr_clus_flter
};

// How the model's configuration sets up voting (bandwidth, iterations, one pose per object or
// per detected class).
PoseOptions recovery_options(const ModelConfig& config);

struct ObjectPose {
  int class_index = 0, object_id = 0;
  std::string name;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // object -> camera: p_cam = R p_obj + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // metres
  bool found = false;   // false: no pose (see `reason`); R, t are the identity
  std::string reason;   // why not found: no point labelled with the class, or a non-finite vote or fit
  int n_points = 0;     // points labelled with this class (after the YCB refinement)
  int n_inliers = 0;    // of them, centre-vote inliers (the keypoint votes used)
  double score = 0;     // n_inliers / n_points (0 when not found)
  std::vector<Eigen::Vector3f> keypoints;  // n_kps voted keypoints, then the voted centre (camera, m)
};

// Per-point class labels (argmax over the logits).
std::vector<int> segment_labels(const HeadOutputs& heads);
// YCB centre-cluster refinement of `labels` (official swin_de_pose/utils/pvn3d_eval_utils_kpls.py cal_frame_poses, use_ctr_clus_flter); returns the labels unchanged when a
// predicted class has no object or no positive radius (the official try/except fallback).
std::vector<int> refine_labels_by_centre_clusters(const HeadOutputs& heads, const std::vector<int>& labels,
                                                  const std::vector<ObjectInfo>& objects, const PoseOptions& options);

std::vector<ObjectPose> recover_poses(const HeadOutputs& heads, const std::vector<ObjectInfo>& objects,
                                      const PoseOptions& options = {});

}  // namespace vkpose
