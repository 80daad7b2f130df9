// A picture a person can judge a pose estimate by: the depth image as a colour map, with each
// object's keypoints, centre and axes projected at its estimated pose.
#pragma once
#include <string>
#include <vector>

#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "src/model_weights.h"
#include "src/pose/pose_recovery.h"

namespace vkpose {

// `model_points` (optional, metres, object frame) are drawn as dots, e.g. mesh vertices.
// Written through a temporary file; throws naming the path on failure.
void write_overlay(const std::string& path, const DepthImage& depth, const CameraIntrinsics& camera,
                   const std::vector<ObjectInfo>& objects, const std::vector<ObjectPose>& poses,
                   const std::vector<std::vector<Eigen::Vector3d>>& model_points = {});

}  // namespace vkpose
