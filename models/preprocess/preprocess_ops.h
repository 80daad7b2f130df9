// The graph nodes of SwinDePose's depth preprocessing (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item; weights_converter/reference/preprocess.py). Each runs one or two
// compute shaders of shaders/preprocess/; preprocess_graph.h wires them together.
#pragma once
#include "engine/op.h"

namespace vkpose {

// normalSpeed's plane fit (before its median): {filled depth f32 [H,W] raw units, camera f32 [4]
// = fx, fy, cx, cy} -> raw normals f32 [H,W,4] (x, y, z, 0).
struct NormalParams {
  int kernel = 5, dist_thr_mm = 2000, diff_thr_mm = 20;
  float raw_per_mm = 1.f;  // depth units per mm: the normals see uint16(depth / raw_per_mm)
};
class DepthNormals : public Op {
 public:
  explicit DepthNormals(NormalParams p) : p_(p) {}
  std::string kind() const override { return "depth_normals"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;

 private:
  NormalParams p_;
};

// The 3x3 per-channel median, the angle degrees and their per-channel valid range:
// raw normals f32 [H,W,4] -> {normals f32 [H,W,3], angles f32 [H,W,3] (360 = invalid),
// range u32 [6] (encoded max/min, see normal_angles.comp)}.
class NormalAngles : public Op {
 public:
  std::string kind() const override { return "normal_angles"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
};

// Per-image min-max scaling to uint8 codes: {angles f32 [H,W,3], range u32 [6]} ->
// {image f32 [H,W,3] (codes 0..255 as floats), scale f32 [6] (lo[3], factor[3])}.
class AngleImage : public Op {
 public:
  std::string kind() const override { return "angle_image"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
};

// The point channels at the chosen pixels: {xyz f32 [N,3] (metres, back_projection.h), image
// f32 [H,W,3] (angle codes or RGB), normals f32 [H,W,3], choose i32 [N]} -> {cld f32 [N,9] =
// xyz | image codes | normal, xyz f32 [N,3], xyz f32 [N,4] (w = 0, for texel reads)}.
class GatherPoints : public Op {
 public:
  std::string kind() const override { return "gather_points"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
};

}  // namespace vkpose
