// Files around an Estimator: depth and colour PNGs, camera intrinsics, the poses as JSON and the
// overlay picture. What the vkpose CLI and examples/consumer use; a robot node feeding camera
// buffers to Estimator::estimate() needs none of it.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <vkpose/vkpose.h>

namespace vkpose::io {

struct DepthFile {
  std::string path;
  int width = 0, height = 0;
  std::vector<uint16_t> data;  // row-major; 0 = no measurement
  DepthU16 view(double scale_mm) const { return {data.data(), width, height, scale_mm, 0}; }
};
// A single-channel 16-bit PNG; throws naming the file otherwise.
DepthFile read_depth_png(const std::string& path);

struct ColorFile {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, R, G, B
  ColorRgb8 view() const { return {rgb.data(), width, height}; }
};
ColorFile read_color_png(const std::string& path);

struct Camera {
  Intrinsics intrinsics;
  int width = 0, height = 0;  // the image size the file states (0: not stated)
};
// "fx,fy,cx,cy", or a JSON file with fx, fy, cx, cy (optional width, height) or a BOP cam_K.
Camera read_camera(const std::string& spec);
// Throws unless a camera that states its image size matches the depth image.
void check_camera_size(const Camera& camera, int depth_width, int depth_height);

// The poses as the CLI prints them: {"model", "valid_pixels", "objects": [{id, name, found,
// [reason], R, t, n_points, score}]}, with "file" first when `file` is not empty. Pretty-printed
// over several lines, or on one line (for one line per frame).
std::string poses_json(const std::vector<Pose>& poses, const std::string& model_path, int valid_pixels,
                       const std::string& file = "", bool one_line = false);

// The depth as a colour map with each found object's box, keypoints and axes; `mesh_ply` (mm)
// adds the model's points, `scene_gt` (BOP scene_gt.json, mm) the ground-truth boxes (yellow).
void write_overlay(const std::string& path, const Estimator& estimator, const DepthFile& depth,
                   const Intrinsics& camera, const std::vector<Pose>& poses, const std::string& mesh_ply = "",
                   const std::string& scene_gt = "");

}  // namespace vkpose::io
