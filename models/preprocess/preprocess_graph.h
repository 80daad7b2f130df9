// SwinDePose's depth preprocessing as engine graph nodes (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item; weights_converter/reference/preprocess.py), and the CPU steps
// that precede it. A frame goes:
//
//   raw uint16 depth --fill_depth (CPU, OpenCV)--> filled depth --select_points (CPU)--> choose
//        filled depth, choose --back_project (CPU, float64)--> xyz of the chosen pixels
//        filled depth, camera, choose, xyz (, colour) --add_preprocessing (GPU)--> image, cld, levels
//
//   ModelConfig c = weights.config();
//   std::vector<float> filled = fill_depth(raw, c.img_h, c.img_w, c);      // depth_fill.h
//   std::vector<int32_t> choose = select_points(filled, c.n_points, seed);  // point_selection.h
//   std::vector<float> xyz = back_project(filled, c.img_w, camera, raw_per_m, choose);
//   Graph g(ctx, "swindepose");
//   PreprocessInputs in = add_preprocessing_inputs(g, c);
//   PreprocessOutputs pre = add_preprocessing(g, c, in);
//   ... pre.image -> Swin, pre.cld + pre.levels -> RandLA-Net ...
//   prog->write_input(in.depth, filled); prog->write_input(in.camera, camera_f32(fx, fy, cx, cy));
//   prog->write_input(in.choose, choose); prog->write_input(in.xyz, xyz);
#pragma once
#include <array>
#include <vector>

#include "engine/graph.h"
#include "models/point_levels.h"
#include "core/model_config.h"

namespace vkpose {

// The graph inputs of one frame (their names, for diagnostics, in quotes).
struct PreprocessInputs {
  Tensor depth;   // "depth" f32 [H, W]: fill_depth's filled depth, raw units
  Tensor camera;  // "camera" f32 [4]: fx, fy, cx, cy float32-rounded, as normalSpeed receives them
  Tensor choose;  // "choose" i32 [N]: pixel indices row * W + col (the host checks the range)
  Tensor xyz;     // "xyz" f32 [N, 3]: back_project() of the chosen pixels, metres
  Tensor color;   // "color" f32 [H, W, 3]: RGB 0..255, only for models whose image_modality is rgb
};

PreprocessInputs add_preprocessing_inputs(Graph& g, const ModelConfig& config);

struct PreprocessOutputs {
  Tensor image;        // f32 [H, W, 3]: what the image branch sees, angle_image or the colour input
  Tensor normals;      // f32 [H, W, 3]: normalSpeed normals after the 3x3 medians
  Tensor angles_deg;   // f32 [H, W, 3]: acos angles in degrees, 360 = invalid
  Tensor angle_image;  // f32 [H, W, 3]: the per-image min-max codes 0..254, 255 = invalid (angle models)
  Tensor angle_scale;  // f32 [6]: per channel lo[3] and factor[3] of the min-max scaling (angle models)
  Tensor cld;          // f32 [N, 9]: xyz (m) | angle codes | normal, at the chosen pixels
  std::vector<PointLevel> levels;  // config.randla_sub_ratio.size() levels (4)
};

// Adds the preprocessing nodes. Throws an Error naming the tensor on a shape mismatch.
PreprocessOutputs add_preprocessing(Graph& g, const ModelConfig& config, const PreprocessInputs& in);

// The point cloud PreprocessOutputs::cld gathered from another image of its shape (the
// reference's angle codes, replayed by parity runs).
Tensor add_point_cloud(Graph& g, const PreprocessInputs& in, Tensor image, Tensor normals);

// Raw depth units per metre of the model's depth (LineMod 1000, YCB-Video 10000).
double raw_units_per_metre(const ModelConfig& config);

// Level sizes: {n_points, n_points / r0, ...}, one more entry than there are levels.
std::vector<int64_t> point_level_sizes(const ModelConfig& config);

std::array<float, 4> camera_f32(double fx, double fy, double cx, double cy);

}  // namespace vkpose
