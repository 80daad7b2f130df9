// BOP'19 results CSV: header "scene_id,im_id,obj_id,score,R,t,time", R = 9 numbers row-major
// separated by spaces (model -> camera), t = 3 numbers in mm, time in seconds (-1 = unknown).
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace vkpose {

struct BopEstimate {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double score = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // mm
  double time = -1;
};

// Throws naming the file and line for a malformed row.
std::vector<BopEstimate> read_bop_results(const std::string& path);
// Writes all rows (full float precision) to a temporary file and renames it into place.
void write_bop_results(const std::string& path, const std::vector<BopEstimate>& estimates);

}  // namespace vkpose
