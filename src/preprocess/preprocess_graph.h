// SwinDePose's depth preprocessing as engine graph nodes (spec §2.3–§3.4), and the CPU steps
// that precede it. A frame goes:
//
//   raw uint16 depth --fill_depth (CPU, OpenCV)--> filled depth --select_points (CPU)--> choose
//        filled depth, camera, choose --add_preprocessing (GPU)--> angle image, cld, levels
//
//   ModelConfig c = weights.config();
//   std::vector<float> filled = fill_depth(raw, c.img_h, c.img_w, c);      // depth_fill.h
//   std::vector<int32_t> choose = select_points(filled, c.n_points, seed);  // point_selection.h
//   Graph g(ctx, "swindepose");
//   Tensor depth = g.input("depth", {DType::F32, {c.img_h, c.img_w}});
//   Tensor cam = g.input("camera", {DType::F32, {4}});        // fx, fy, cx, cy as float32
//   Tensor idx = g.input("choose", {DType::I32, {c.n_points}});
//   PreprocessOutputs pre = add_preprocessing(g, c, depth, cam, idx);
//   ... pre.angle_image -> Swin, pre.cld + pre.levels -> RandLA-Net ...
//   prog->write_input("depth", filled); prog->write_input("camera", camera_f32(fx, fy, cx, cy));
//   prog->write_input("choose", choose);
#pragma once
#include <array>
#include <vector>

#include "engine/graph.h"
#include "models/point_levels.h"
#include "src/model_weights.h"

namespace vkpose {

struct PreprocessOutputs {
  Tensor normals;      // f32 [H, W, 3]: normalSpeed normals after the 3x3 medians
  Tensor angles_deg;   // f32 [H, W, 3]: acos angles in degrees, 360 = invalid
  Tensor angle_image;  // f32 [H, W, 3]: the per-image min-max codes 0..254, 255 = invalid (Swin input)
  Tensor angle_scale;  // f32 [6]: per channel lo[3] and factor[3] of the min-max scaling
  Tensor cld;          // f32 [N, 9]: xyz (m) | angle codes | normal, at the chosen pixels
  std::vector<PointLevel> levels;  // config.randla_sub_ratio.size() levels (4)
};

// Adds the preprocessing nodes. filled_depth: f32 [img_h, img_w] from fill_depth (raw units);
// camera: f32 [4] = fx, fy, cx, cy (float32-rounded, as normalSpeed receives them);
// choose: i32 [n_points] pixel indices row * W + col (select_points or choose.bin; the host
// checks the range, the kernel clamps). Throws an Error naming the tensor on a shape mismatch.
PreprocessOutputs add_preprocessing(Graph& g, const ModelConfig& config, Tensor filled_depth, Tensor camera,
                                    Tensor choose);

// Level sizes: {n_points, n_points / r0, ...}, one more entry than there are levels.
std::vector<int64_t> point_level_sizes(const ModelConfig& config);

std::array<float, 4> camera_f32(double fx, double fy, double cx, double cy);

}  // namespace vkpose
