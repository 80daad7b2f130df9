#include "src/io/overlay.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace vkpose {
namespace {

bool project(const CameraIntrinsics& k, const Eigen::Vector3d& p, cv::Point* out) {
  if (p.z() <= 1e-6) return false;
  *out = cv::Point(int(std::lround(k.fx * p.x() / p.z() + k.cx)), int(std::lround(k.fy * p.y() / p.z() + k.cy)));
  return true;
}

}  // namespace

void write_overlay(const std::string& path, const DepthImage& depth, const CameraIntrinsics& camera,
                   const std::vector<ObjectInfo>& objects, const std::vector<ObjectPose>& poses,
                   const std::vector<std::vector<Eigen::Vector3d>>& model_points) {
  // Colour map over the valid depth range; missing depth stays black.
  uint16_t lo = 65535, hi = 0;
  for (uint16_t d : depth.data)
    if (d) lo = std::min(lo, d), hi = std::max(hi, d);
  cv::Mat grey(depth.height, depth.width, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < depth.height; ++r)
    for (int c = 0; c < depth.width; ++c)
      if (uint16_t d = depth.at(r, c))
        grey.at<uint8_t>(r, c) = uint8_t(255 - 254.0 * (d - lo) / std::max(1, hi - lo));
  cv::Mat image;
  cv::applyColorMap(grey, image, cv::COLORMAP_TURBO);
  image.setTo(cv::Scalar(0, 0, 0), grey == 0);

  for (size_t i = 0; i < poses.size(); ++i) {
    const ObjectPose& p = poses[i];
    if (!p.found) continue;
    const ObjectInfo* obj = nullptr;
    for (const ObjectInfo& o : objects)
      if (o.class_index == p.class_index) obj = &o;
    if (!obj) continue;
    auto cam = [&](const Eigen::Vector3d& x) { return Eigen::Vector3d(p.R * x + p.t); };
    if (i < model_points.size())
      for (const Eigen::Vector3d& v : model_points[i]) {
        cv::Point q;
        if (project(camera, cam(v), &q)) cv::circle(image, q, 1, cv::Scalar(255, 255, 255), cv::FILLED);
      }
    const Eigen::Vector3d centre(obj->center[0], obj->center[1], obj->center[2]);
    cv::Point o, q;
    if (!project(camera, cam(centre), &o)) continue;
    const double axis = obj->diameter / 2;
    const cv::Scalar colours[3] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};  // x red, y green, z blue (BGR)
    for (int a = 0; a < 3; ++a)
      if (project(camera, cam(centre + axis * Eigen::Vector3d::Unit(a)), &q)) cv::line(image, o, q, colours[a], 2, cv::LINE_AA);
    for (const auto& k : obj->keypoints)
      if (project(camera, cam(Eigen::Vector3d(k[0], k[1], k[2])), &q))
        cv::drawMarker(image, q, cv::Scalar(255, 255, 255), cv::MARKER_CROSS, 10, 2);
    cv::putText(image, obj->name, o + cv::Point(8, -8), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
  }
  const std::string tmp = path + ".partial.png";
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, image);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot write the overlay image");
  }
}

}  // namespace vkpose
