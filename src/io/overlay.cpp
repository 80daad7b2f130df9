#include "src/io/overlay.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace vkpose {
namespace {

// Pixel of camera point p in the overlay, which is the depth image enlarged `scale` times.
bool project(const CameraIntrinsics& k, int scale, const Eigen::Vector3d& p, cv::Point* out) {
  if (p.z() <= 1e-6) return false;
  *out = cv::Point(int(std::lround(scale * (k.fx * p.x() / p.z() + k.cx + 0.5) - 0.5)),
                   int(std::lround(scale * (k.fy * p.y() / p.z() + k.cy + 0.5) - 0.5)));
  return true;
}

// The 12 edges of the object-frame box around the keypoints, at pose (R, t).
void draw_box(cv::Mat& image, const CameraIntrinsics& k, int scale, const ObjectInfo& obj, const ObjectPose& p,
              const cv::Scalar& colour, int thickness, int line_type) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& q : obj.keypoints)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
  cv::Point c[8];
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d v(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
    if (!project(k, scale, p.R * v + p.t, &c[i])) return;
  }
  for (int i = 0; i < 8; ++i)
    for (int bit = 1; bit < 8; bit <<= 1)
      if (!(i & bit)) cv::line(image, c[i], c[i | bit], colour, thickness, line_type);
}

const ObjectInfo* find_object(const std::vector<ObjectInfo>& objects, int class_index, int object_id) {
  for (const ObjectInfo& o : objects)
    if (o.class_index == class_index || o.id == object_id) return &o;
  return nullptr;
}

}  // namespace

void write_overlay(const std::string& path, const DepthImage& depth, const CameraIntrinsics& camera,
                   const std::vector<ObjectInfo>& objects, const std::vector<ObjectPose>& poses,
                   const std::vector<std::vector<Eigen::Vector3d>>& model_points,
                   const std::vector<ObjectPose>& ground_truth, const std::vector<std::array<int, 4>>& windows) {
  // Colour map over the valid depth range; missing depth stays black.
  uint16_t lo = 65535, hi = 0;
  for (uint16_t d : depth.data)
    if (d) lo = std::min(lo, d), hi = std::max(hi, d);
  cv::Mat grey(depth.height, depth.width, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < depth.height; ++r)
    for (int c = 0; c < depth.width; ++c)
      if (uint16_t d = depth.at(r, c))
        grey.at<uint8_t>(r, c) = uint8_t(255 - 254.0 * (d - lo) / std::max(1, hi - lo));
  cv::Mat small;
  cv::applyColorMap(grey, small, cv::COLORMAP_TURBO);
  small.setTo(cv::Scalar(0, 0, 0), grey == 0);
  const int scale = std::max(1, (640 + depth.width - 1) / depth.width);
  cv::Mat image;
  cv::resize(small, image, cv::Size(), scale, scale, cv::INTER_NEAREST);


  for (size_t i = 0; i < poses.size() && i < windows.size(); ++i)
    if (windows[i][2] > 0 && windows[i][3] > 0)
      cv::rectangle(image, cv::Rect(windows[i][0] * scale, windows[i][1] * scale, windows[i][2] * scale, windows[i][3] * scale),
                    cv::Scalar(255, 255, 255), 1);
  for (size_t i = 0; i < poses.size(); ++i) {
    const ObjectPose& p = poses[i];
    if (!p.found) continue;
    const ObjectInfo* obj = find_object(objects, p.class_index, -1);
    if (!obj) continue;
    auto cam = [&](const Eigen::Vector3d& x) { return Eigen::Vector3d(p.R * x + p.t); };
    if (i < model_points.size())
      for (const Eigen::Vector3d& v : model_points[i]) {
        cv::Point q;
        if (project(camera, scale, cam(v), &q)) cv::circle(image, q, 1, cv::Scalar(255, 255, 255), cv::FILLED);
      }
    draw_box(image, camera, scale, *obj, p, cv::Scalar(255, 0, 255), 2, cv::LINE_AA);
    const Eigen::Vector3d centre(obj->center[0], obj->center[1], obj->center[2]);
    cv::Point o, q;
    if (!project(camera, scale, cam(centre), &o)) continue;
    const double axis = obj->diameter / 2;
    const cv::Scalar colours[3] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};  // x red, y green, z blue (BGR)
    for (int a = 0; a < 3; ++a)
      if (project(camera, scale, cam(centre + axis * Eigen::Vector3d::Unit(a)), &q)) cv::line(image, o, q, colours[a], 2, cv::LINE_AA);
    for (const auto& k : obj->keypoints)
      if (project(camera, scale, cam(Eigen::Vector3d(k[0], k[1], k[2])), &q))
        cv::drawMarker(image, q, cv::Scalar(255, 255, 255), cv::MARKER_CROSS, 10, 2);
    cv::putText(image, obj->name, o + cv::Point(8, -8), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
  }
  // The ground truth last and thin, so that it shows on top of an estimate that covers it.
  for (const ObjectPose& g : ground_truth)
    if (const ObjectInfo* obj = find_object(objects, -1, g.object_id))
      draw_box(image, camera, scale, *obj, g, cv::Scalar(0, 255, 255), 1, cv::LINE_8);
  if (!ground_truth.empty())
    cv::putText(image, "ground truth: yellow box, estimate: magenta", cv::Point(8, image.rows - 10),
                cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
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
