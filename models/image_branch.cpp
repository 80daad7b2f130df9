#include "models/image_branch.h"

#include "engine/ops/resample.h"

namespace vkpose {

ImageBranch add_image_branch(const WeightTensors& w, Tensor angle_image, Tensor choose, bool winograd) {
  Graph& g = w.graph();
  ImageBranch b;
  b.swin = add_swin_transformer(w, angle_image);
  b.uper = add_uper_head(w, b.swin.stages, winograd);
  // Upsample(size=[H, W], bilinear) then gather at `choose`, fused: the full-resolution map
  // (256 x H x W) is never built.
  const TensorDesc& image = g.desc(angle_image);
  const auto scope = g.scope("image.sample");
  b.point_features = ops::sample_at_pixels(g, b.uper.out, choose, image.dim(0), image.dim(1));
  return b;
}

}  // namespace vkpose
