// Readers for BOP-format annotations (https://github.com/thodan/bop_toolkit/blob/master/docs/
// bop_datasets_format.md). Units as in BOP: mm for translations, models and diameters.
#pragma once
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace vkpose {

struct BopGt {  // one object instance of scene_gt.json
  int obj_id = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // model -> camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // mm
};

struct BopCamera {  // one entry of scene_camera.json
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  double depth_scale = 1.0;  // depth PNG value * depth_scale = mm
};

struct BopTarget {  // one entry of test_targets_bop19.json
  int scene_id = 0, im_id = 0, obj_id = 0, inst_count = 0;
};

struct BopSymmetry {  // a discrete symmetry: p -> R p + t (t in mm)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct BopContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ(), offset = Eigen::Vector3d::Zero();
};

struct BopModelInfo {
  double diameter = 0;  // mm
  std::vector<BopSymmetry> symmetries_discrete;
  std::vector<BopContinuousSymmetry> symmetries_continuous;
};

// im_id -> instances, in file order (gt_id = index).
std::map<int, std::vector<BopGt>> read_scene_gt(const std::string& path);
std::map<int, BopCamera> read_scene_camera(const std::string& path);
// im_id -> visib_fract per gt_id.
std::map<int, std::vector<double>> read_scene_gt_visib_fract(const std::string& path);
std::map<int, BopModelInfo> read_models_info(const std::string& path);
std::vector<BopTarget> read_targets(const std::string& path);

}  // namespace vkpose
