// A whole frame to one verified pose per object, in three steps that the frame pipeline runs on
// different threads for different frames (one call of each at a time):
//   plan()    CPU: the frame at the model's focal length (InputPlan), its supporting planes and
//             object proposals, the network's windows (best proposals first, at most
//             max_windows; a whole-frame model: its one mapped input), each prepared for the
//             network (hole filling, point selection);
//   run()     GPU: the network on every window;
//   finish()  CPU: per object, the network's pose on each window, turned about the object's up
//             axis into yaw hypotheses, each refined by ICP against the object's surface
//             (src/refine), the best verified against the measured depth (src/verify); the
//             best-verified pose over all windows is the object's, found when its verification
//             passes. A model without surfaces (or refinement off) keeps the network's pose of the
//             first window that finds the object, unverified. The keypoints' votes and the
//             windows' searches are shared out to the given workers.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/worker_pool.h"
#include "src/io/color_image.h"
#include "src/io/depth_image.h"
#include "src/pipeline/input_plan.h"
#include "src/pipeline/pose_estimator.h"
#include "src/proposals/object_proposals.h"
#include "src/refine/surface_icp.h"
#include "src/refine/surface_index.h"
#include "src/scene/metric_depth.h"
#include "src/scene/surface_model.h"
#include "src/verify/depth_agreement.h"

namespace vkpose {

struct SearchSettings {
  FrameFit fit = FrameFit::Auto;
  int crop_x = -1, crop_y = -1;  // FrameFit::Crop: the window's corner (-1: centred)
  int max_windows = 4;           // network runs per frame when proposals choose the windows
  int yaw_hypotheses = 12;       // per window and object (1: the network's pose alone)
  bool refine = true;            // ICP and verification, where the model carries surfaces
  // Verification (chosen on the validation stream, weights_converter/training/make_testset.py --stream
  // validation; README, "Accuracy"). Found needs all four.
  double agreement_tolerance = 0.05;  // |rendered - measured| within this share of the diameter agrees
  double min_score = 0.85;            // this share of the visible pixels agree
  double min_outline = 0.55;          // the measured depth steps back at this share of the outline
  double min_visible = 0.15;          // this share of the rendered pixels are visible (measured, not occluded)
  double min_in_image = 0.5;          // this share of the object's camera-facing surface is inside the image
};

// One network input cut out of the frame.
struct NetworkWindow {
  std::array<int, 4> rect{};  // x, y, width, height in the search frame's pixels (a resized whole frame: the frame)
  DepthImage depth;           // the model's input size and unit
  CameraIntrinsics camera;
  ColorImage color;           // colour models
  PreparedFrame prepared;
};

// One frame's CPU results, reused frame after frame (its buffers keep their capacity).
struct FramePlan {
  MetricDepth scene;  // what proposals, refinement and verification see: the frame in metres
  bool searched = false;  // proposals chose the windows
  std::vector<SupportPlane> planes;
  std::vector<ObjectProposal> proposals;
  std::vector<NetworkWindow> windows;
  DepthImage rescaled;        // scratch: the frame at the trained focal length, when it differs
  ColorImage rescaled_color;
};

struct PoseStage {  // a pose of an intermediate step, for evaluation and the JSON
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool found = false;
};

struct VerifiedPose {
  ObjectPose pose;  // the result: R, t, found, reason; pose.score is the verification score when verified
  bool verified = false;    // pose.score = DepthAgreement::score of the final pose
  std::string refinement;   // "icp", or "none: <why>"
  int window = -1;          // index into FramePlan::windows of the pose's window (-1: none)
  std::array<int, 4> window_rect{};
  PoseStage network;        // the network's pose on the first window (before hypotheses, ICP, verification)
  PoseStage refined;        // that pose refined by ICP alone (no hypotheses, no verification)
  PoseStage initial;        // the chosen hypothesis before its ICP
  double residual_m = 0, inlier_fraction = 0;  // of the final ICP
  DepthAgreement agreement;                    // of the final pose
  int hypotheses = 0;                          // poses refined and compared for this object
};

struct SearchTimes {  // finish()
  double voting = 0, refine_verify = 0;
};

class PoseSearch {
 public:
  // Reads the objects' surfaces from `weights` (before the network's build releases its pages).
  PoseSearch(const ModelWeights& weights, SearchSettings settings);
  // `surfaces`: one per object (empty where there is none).
  PoseSearch(const ModelConfig& config, std::vector<ObjectInfo> objects, std::vector<SurfaceModel> surfaces,
             SearchSettings settings);

  // `depth` in `depth_scale_mm` per unit, the caller's camera and (colour models) its colour
  // image of the same size. Throws what the network's preparation throws for a frame that has
  // no usable depth at all (a single window); in a search a window without enough depth is skipped.
  void plan(const PoseEstimator& network, const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm, const ColorImage* color,
            FramePlan& out) const;
  void run(PoseEstimator& network, const FramePlan& plan, std::vector<HeadOutputs>& heads, double* ms = nullptr) const;
  std::vector<VerifiedPose> finish(const FramePlan& plan, const std::vector<HeadOutputs>& heads, WorkerPool& workers,
                                   SearchTimes* times = nullptr) const;

  const SearchSettings& settings() const { return settings_; }
  bool has_surfaces() const;

 private:
  struct ObjectModel {
    SurfaceModel surface;
    std::unique_ptr<SurfaceIndex> index;
    double spacing_m = 0;  // surface_point_spacing(surface)
  };
  // `window` is overwritten (its buffers reused).
  void prepare_window(const PoseEstimator& network, const DepthImage& frame, const CameraIntrinsics& camera,
                      double depth_scale_mm, const ColorImage* color, const MappingOptions& mapping,
                      NetworkWindow& window) const;
  std::string verification_failure(const DepthAgreement& agreement) const;
  VerifiedPose verify_object(const FramePlan& plan, const std::vector<ObjectPose>& network, size_t object,
                             WorkerPool& workers) const;

  static std::vector<SurfaceModel> read_surfaces(const ModelWeights& weights);

  ModelConfig config_;
  std::vector<ObjectInfo> objects_info_;
  SearchSettings settings_;
  std::vector<ObjectModel> objects_;  // per weights.objects()
};

}  // namespace vkpose
