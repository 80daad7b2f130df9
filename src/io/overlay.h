// A picture a person can judge a pose estimate by: the depth image as a colour map (enlarged to
// at least 640 pixels wide), with each object's 3-D box (the box of its keypoints), keypoints,
// centre and axes projected at its estimated pose, the frame region the network saw for it (a
// thin white rectangle), and the box of a ground-truth pose in yellow.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "core/model_config.h"
#include "src/pose/pose_recovery.h"

namespace vkpose {

// `model_points` (optional, metres, object frame) are drawn as dots, e.g. mesh vertices.
// `ground_truth` (optional): poses matched to `objects` by object_id. `windows` (optional, one
// per pose): x, y, width, height of the network's window in the depth image's pixels.
// Written through a temporary file; throws naming the path on failure.
void write_overlay(const std::string& path, const DepthImage& depth, const CameraIntrinsics& camera,
                   const std::vector<ObjectInfo>& objects, const std::vector<ObjectPose>& poses,
                   const std::vector<std::vector<Eigen::Vector3d>>& model_points = {},
                   const std::vector<ObjectPose>& ground_truth = {},
                   const std::vector<std::array<int, 4>>& windows = {});

}  // namespace vkpose
