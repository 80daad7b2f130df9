#include "models/swindepose.h"

namespace vkpose {

SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, int64_t height, int64_t width) {
  const ModelConfig& c = weights.config();
  SwinDePoseGraph s;
  s.depth = g.input("depth", {DType::F32, {height, width}});
  s.camera = g.input("camera", {DType::F32, {4}});
  s.choose = g.input("choose", {DType::I32, {c.n_points}});

  g.set_scope("preprocess");
  s.pre = add_preprocessing(g, c, s.depth, s.camera, s.choose);
  g.set_scope("");

  s.image = add_image_branch(WeightTensors(g, weights), s.pre.angle_image, s.choose);
  s.points = add_randla_net(g, weights, s.pre.cld, s.pre.levels);
  s.fused = add_fused_features(g, weights, s.image.point_features, s.points.features());
  s.heads = add_heads(g, weights, s.fused);
  return s;
}

}  // namespace vkpose
