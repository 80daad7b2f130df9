// vkpose/io.h over the internal readers (src/io/) and the overlay.
#include <vkpose/io.h>

#include <sstream>

#include "core/error.h"
#include "src/api/estimator_impl.h"
#include "src/io/bop_dataset.h"
#include "src/io/camera.h"
#include "src/io/color_image.h"
#include "src/io/depth_image.h"
#include "src/io/overlay.h"
#include "src/io/ply_mesh.h"
#include "core/json.h"

namespace vkpose::io {
namespace {

// The first image's instances of a BOP scene_gt.json (mm), as poses for the overlay (m).
std::vector<ObjectPose> ground_truth(const std::string& path) {
  const auto gt = read_scene_gt(path);
  if (gt.empty()) throw Error(path + ": no image in the ground truth");
  std::vector<ObjectPose> out;
  for (const BopGt& g : gt.begin()->second) {
    ObjectPose p;
    p.object_id = g.obj_id, p.R = g.R, p.t = g.t / 1000.0, p.found = true;
    out.push_back(p);
  }
  return out;
}

}  // namespace

DepthFile read_depth_png(const std::string& path) {
  DepthImage d = vkpose::read_depth_png(path);
  return {path, d.width, d.height, std::move(d.data)};
}

ColorFile read_color_png(const std::string& path) {
  ColorImage c = vkpose::read_color_png(path);
  return {c.width, c.height, std::move(c.rgb)};
}

Camera read_camera(const std::string& spec) {
  const CameraIntrinsics c = parse_camera(spec);
  return {{c.fx, c.fy, c.cx, c.cy}, c.width, c.height};
}

void check_camera_size(const Camera& c, int width, int height) {
  if ((c.width && c.width != width) || (c.height && c.height != height))
    throw Error("camera is for " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                " images, the depth image is " + std::to_string(width) + "x" + std::to_string(height));
}

namespace {

std::string rigid_json(const StagePose& p) {
  std::ostringstream s;
  s.precision(9);
  s << "{\"found\": " << (p.found ? "true" : "false") << ", \"R\": [";
  for (int a = 0; a < 3; ++a) s << (a ? ", " : "") << "[" << p.R[a][0] << ", " << p.R[a][1] << ", " << p.R[a][2] << "]";
  s << "], \"t\": [" << p.t[0] << ", " << p.t[1] << ", " << p.t[2] << "]}";
  return s.str();
}

}  // namespace

std::string poses_json(const std::vector<Pose>& poses, const std::string& model_path, int valid_pixels,
                       const std::string& file, bool one_line) {
  const char* nl = one_line ? "" : "\n";
  const char* in1 = one_line ? "" : "  ";
  const char* in2 = one_line ? " " : "\n    ";
  const char* in3 = one_line ? " " : "\n     ";
  std::ostringstream s;
  s.precision(9);
  s << "{" << nl << in1;
  if (!file.empty()) s << "\"file\": " << json_quote(file) << "," << (one_line ? " " : "\n  ");
  s << "\"model\": " << json_quote(model_path) << "," << (one_line ? " " : "\n  ") << "\"valid_pixels\": " << valid_pixels
    << "," << (one_line ? " " : "\n  ") << "\"objects\": [";
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose& p = poses[i];
    // Not-found poses are the identity and found poses finite (recover_poses), so the JSON is valid.
    s << (i ? "," : "") << in2 << "{\"id\": " << p.id << ", \"name\": " << json_quote(p.name)
      << ", \"found\": " << (p.found ? "true" : "false");
    if (!p.found) s << ", \"reason\": " << json_quote(p.reason);
    s << "," << in3 << "\"R\": [";
    for (int a = 0; a < 3; ++a) s << (a ? ", " : "") << "[" << p.R[a][0] << ", " << p.R[a][1] << ", " << p.R[a][2] << "]";
    s << "]," << in3 << "\"t\": [" << p.t[0] << ", " << p.t[1] << ", " << p.t[2] << "], \"n_points\": " << p.points
      << ", \"score\": " << p.score << ", \"verified\": " << (p.verified ? "true" : "false");
    s << "," << in3 << "\"window\": [" << p.window[0] << ", " << p.window[1] << ", " << p.window[2] << ", " << p.window[3]
      << "], \"hypotheses\": " << p.hypotheses;
    s << "," << in3 << "\"network\": " << rigid_json(p.network);
    if (p.verified)
      s << "," << in3 << "\"verification\": {\"score\": " << p.score << ", \"visible_fraction\": " << p.visible_fraction
        << ", \"in_image_fraction\": " << p.in_image_fraction << ", \"outline_fraction\": " << p.outline_fraction << "}";
    if (p.refinement == "icp") {
      s << "," << in3 << "\"refinement\": {\"method\": \"icp\", \"before\": " << rigid_json(p.initial)
        << ", \"residual_mm\": " << p.residual_m * 1000 << ", \"inlier_fraction\": " << p.inlier_fraction << "}";
    } else {
      s << "," << in3 << "\"refinement\": {\"method\": \"none\", \"why\": " << json_quote(p.refinement) << "}";
    }
    s << "}";
  }
  s << (one_line ? "" : "\n  ") << "]" << nl << "}\n";
  return s.str();
}

void write_overlay(const std::string& path, const Estimator& estimator, const DepthFile& depth, const Intrinsics& k,
                   const std::vector<Pose>& poses, const std::string& mesh_ply, const std::string& scene_gt) {
  std::vector<std::vector<Eigen::Vector3d>> mesh_points;
  if (!mesh_ply.empty()) {  // PLY in mm
    std::vector<Eigen::Vector3d> pts;
    for (const Eigen::Vector3d& v : read_ply(mesh_ply).vertices) pts.push_back(v / 1000.0);
    mesh_points.push_back(std::move(pts));
  }
  const std::vector<ObjectPose> gt = scene_gt.empty() ? std::vector<ObjectPose>{} : ground_truth(scene_gt);
  const ModelWeights& w = *estimator.impl_->weights;
  std::vector<ObjectPose> internal;
  std::vector<std::array<int, 4>> windows;
  for (const Pose& p : poses) {
    windows.push_back(p.window);
    internal.push_back(to_internal(p));
    for (const ObjectInfo& o : w.objects())
      if (o.id == p.id) internal.back().class_index = o.class_index;
  }
  write_overlay(path, DepthImage{depth.width, depth.height, depth.data}, CameraIntrinsics{k.fx, k.fy, k.cx, k.cy},
                w.objects(), internal, mesh_points, gt, windows);
}

}  // namespace vkpose::io
