#include "models/swindepose.h"

#include "engine/error.h"

namespace vkpose {

SwinDePoseGraph add_swindepose(Graph& g, const ModelWeights& weights, const SwinDePoseOptions& options) {
  const ModelConfig& c = weights.config();
  if (options.replay_angles && c.uses_color())
    throw Error("the model " + weights.path() + " sees the colour image: it has no angle image to replay");
  SwinDePoseGraph s;
  s.in = add_preprocessing_inputs(g, c);
  Tensor image;
  {
    const auto stage = g.scope("preprocess");
    s.stages.preprocess = stage.scope();
    s.pre = add_preprocessing(g, c, s.in);
    image = s.pre.image, s.cld = s.pre.cld;
    if (options.replay_angles) {
      image = s.replay.angle_image = g.input("replay.angles", g.desc(s.pre.angle_image));
      s.cld = add_point_cloud(g, s.in, image, s.pre.normals);
    }
  }
  s.levels = s.pre.levels;
  if (options.replay_indices)
    for (size_t i = 0; i < s.levels.size(); ++i) {
      const std::string n = std::to_string(i);
      s.replay.nei.push_back(s.levels[i].nei = g.input("replay.nei" + n, g.desc(s.pre.levels[i].nei)));
      s.replay.sub.push_back(s.levels[i].sub = g.input("replay.sub" + n, g.desc(s.pre.levels[i].sub)));
      s.replay.interp.push_back(s.levels[i].interp = g.input("replay.interp" + n, g.desc(s.pre.levels[i].interp)));
    }

  // The stages' scopes have no names of their own: the profile keeps the names inside them
  // ("swin.stage1", "randla.enc0", ...).
  const FloatStorageScope network(g, options.storage);
  {
    const auto stage = g.scope("");
    s.stages.image_branch = stage.scope();
    s.image = add_image_branch(WeightTensors(g, weights), image, s.in.choose, options.winograd);
  }
  {
    const auto stage = g.scope("");
    s.stages.point_branch = stage.scope();
    s.points = add_randla_net(g, weights, s.cld, s.levels);
  }
  {
    const auto stage = g.scope("");
    s.stages.heads = stage.scope();
    s.fused = add_fused_features(g, weights, s.image.point_features, s.points.features());
    s.heads = add_heads(g, weights, s.fused);
  }
  s.out = {s.pre.levels[0].xyz, s.heads.seg, s.heads.ctr, s.heads.kp};
  g.output("xyz0", s.out.xyz);
  g.output("seg", s.out.seg);
  g.output("ctr", s.out.ctr);
  g.output("kp", s.out.kp);
  return s;
}

}  // namespace vkpose
