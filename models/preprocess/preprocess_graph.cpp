#include "models/preprocess/preprocess_graph.h"

#include <cmath>
#include <memory>

#include "core/error.h"
#include "engine/ops/knn.h"
#include "models/preprocess/preprocess_ops.h"

namespace vkpose {
namespace {

void expect_desc(const Graph& g, Tensor t, const TensorDesc& want, const char* what) {
  if (!t.valid()) throw Error(std::string("add_preprocessing: ") + what + " is not a tensor");
  if (!(g.desc(t) == want))
    throw Error(std::string("add_preprocessing: ") + what + " is " + g.desc(t).str() + ", expected " + want.str());
}

}  // namespace

std::vector<int64_t> point_level_sizes(const ModelConfig& c) {
  std::vector<int64_t> n = {c.n_points};
  for (int r : c.randla_sub_ratio) {
    if (r < 1) throw Error("randla_sub_ratio entries must be >= 1");
    n.push_back(n.back() / r);
  }
  return n;
}

std::array<float, 4> camera_f32(double fx, double fy, double cx, double cy) {
  return {float(fx), float(fy), float(cx), float(cy)};
}

double raw_units_per_metre(const ModelConfig& c) { return std::round(1.0 / c.depth_to_m); }

PreprocessInputs add_preprocessing_inputs(Graph& g, const ModelConfig& c) {
  PreprocessInputs in;
  in.depth = g.input("depth", {DType::F32, {c.img_h, c.img_w}});
  in.camera = g.input("camera", {DType::F32, {4}});
  in.choose = g.input("choose", {DType::I32, {c.n_points}});
  in.xyz = g.input("xyz", {DType::F32, {c.n_points, 3}});
  if (c.uses_color()) in.color = g.input("color", {DType::F32, {c.img_h, c.img_w, 3}});
  return in;
}

PreprocessOutputs add_preprocessing(Graph& g, const ModelConfig& c, const PreprocessInputs& in) {
  expect_desc(g, in.depth, {DType::F32, {c.img_h, c.img_w}}, "filled_depth");
  expect_desc(g, in.camera, {DType::F32, {4}}, "camera");
  expect_desc(g, in.choose, {DType::I32, {c.n_points}}, "choose");
  expect_desc(g, in.xyz, {DType::F32, {c.n_points, 3}}, "xyz");
  if (c.uses_color()) expect_desc(g, in.color, {DType::F32, {c.img_h, c.img_w, 3}}, "color");
  const double raw_per_mm = std::round(raw_units_per_metre(c) / 1000.0);
  if (raw_per_mm < 1) throw Error("add_preprocessing: depth_to_m must be at most 0.001 (got " + std::to_string(c.depth_to_m) + ")");

  PreprocessOutputs out;
  NormalParams np{c.normal_kernel, c.normal_dist_thr, c.normal_diff_thr, float(raw_per_mm)};
  const Tensor raw = g.add1(std::make_unique<DepthNormals>(np), {in.depth, in.camera}, "normals.plane_fit");
  const auto na = g.add(std::make_unique<NormalAngles>(), {raw}, "normals.median_angles");
  out.normals = na[0];
  out.angles_deg = na[1];
  if (c.uses_color()) {
    out.image = in.color;
  } else {
    const auto img = g.add(std::make_unique<AngleImage>(), {na[1], na[2]}, "angle_image");
    out.angle_image = out.image = img[0];
    out.angle_scale = img[1];
  }
  const auto pts = g.add(std::make_unique<GatherPoints>(), {in.xyz, out.image, out.normals, in.choose}, "gather_points");
  out.cld = pts[0];

  const std::vector<int64_t> n = point_level_sizes(c);
  Tensor xyz = pts[1], xyz4 = pts[2];
  for (size_t i = 0; i + 1 < n.size(); ++i) {
    const std::string lv = "level" + std::to_string(i);
    if (n[i + 1] < 1) throw Error("add_preprocessing: level " + std::to_string(i + 1) + " has no points");
    PointLevel l;
    l.xyz = i == 0 ? xyz : ops::slice_rows(g, xyz, n[i], lv + ".xyz");
    const Tensor s4 = i == 0 ? xyz4 : ops::slice_rows(g, xyz4, n[i], lv + ".xyz4");
    const Tensor next4 = ops::slice_rows(g, xyz4, n[i + 1], lv + ".next_xyz4");
    l.nei = ops::knn(g, s4, s4, c.randla_k, lv + ".knn");
    l.sub = ops::slice_rows(g, l.nei, n[i + 1], lv + ".sub");
    l.interp = ops::knn(g, next4, s4, 1, lv + ".interp");
    out.levels.push_back(l);
  }
  return out;
}

Tensor add_point_cloud(Graph& g, const PreprocessInputs& in, Tensor image, Tensor normals) {
  return g.add(std::make_unique<GatherPoints>(), {in.xyz, image, normals, in.choose}, "gather_points")[0];
}

}  // namespace vkpose
