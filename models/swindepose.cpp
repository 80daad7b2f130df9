#include "models/swindepose.h"

namespace vkpose {
namespace {

// The point levels with their neighbour, sub-sampling and interpolation indices replaced by graph
// inputs "replay.nei<i>", "replay.sub<i>", "replay.interp<i>" of the same shapes.
std::vector<PointLevel> replayed_levels(Graph& g, const std::vector<PointLevel>& own) {
  std::vector<PointLevel> levels = own;
  for (size_t i = 0; i < levels.size(); ++i) {
    const std::string s = std::to_string(i);
    levels[i].nei = g.input("replay.nei" + s, g.desc(own[i].nei));
    levels[i].sub = g.input("replay.sub" + s, g.desc(own[i].sub));
    levels[i].interp = g.input("replay.interp" + s, g.desc(own[i].interp));
  }
  return levels;
}

}  // namespace

SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, const SwinDePoseOptions& options) {
  const ModelConfig& c = weights.config();
  SwinDePoseGraph s;
  s.in = add_preprocessing_inputs(g, c);

  g.set_scope("preprocess");
  s.pre = add_preprocessing(g, c, s.in);
  g.set_scope("");
  s.levels = options.replay_indices ? replayed_levels(g, s.pre.levels) : s.pre.levels;

  const FloatStorageScope network(g, options.storage);
  s.image = add_image_branch(WeightTensors(g, weights), s.pre.image, s.in.choose, options.winograd);
  s.points = add_randla_net(g, weights, s.pre.cld, s.levels);
  s.fused = add_fused_features(g, weights, s.image.point_features, s.points.features());
  s.heads = add_heads(g, weights, s.fused);
  return s;
}

}  // namespace vkpose
