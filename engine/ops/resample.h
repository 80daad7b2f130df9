// Spatial resampling of channels-last images [h, w, C]: bilinear resize (optionally added to
// another tensor), bilinear samples at listed pixels of a virtual resized image, adaptive
// average pooling and the 2x2 space-to-depth of mmseg's PatchMerging.
#pragma once
#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// {x [h, w, C]} or {x, addend [oh, ow, C]} -> [oh, ow, C]; PyTorch bilinear, align_corners=False.
class ResizeBilinear : public Op {
 public:
  ResizeBilinear(int64_t oh, int64_t ow) : oh_(oh), ow_(ow) {}
  std::string kind() const override { return "resize_bilinear"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  int64_t oh_, ow_;
};

// {x [h, w, C], pixels [N] i32} -> [N, C]: the bilinear resize of x to oh x ow, evaluated only
// at the row-major pixel indices listed (clamped into the image).
class SampleAtPixels : public Op {
 public:
  SampleAtPixels(int64_t oh, int64_t ow) : oh_(oh), ow_(ow) {}
  std::string kind() const override { return "sample_at_pixels"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  int64_t oh_, ow_;
};

// x [h, w, C] -> [oh, ow, C], PyTorch's AdaptiveAvgPool2d bins.
class AdaptiveAvgPool : public Op {
 public:
  AdaptiveAvgPool(int64_t oh, int64_t ow) : oh_(oh), ow_(ow) {}
  std::string kind() const override { return "adaptive_avg_pool"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }

 private:
  int64_t oh_, ow_;
};

// x [h, w, C] -> [ceil(h/2), ceil(w/2), 4C], channel 4c + 2di + dj = x[2i+di, 2j+dj, c].
class PatchMerge : public Op {
 public:
  std::string kind() const override { return "patch_merge"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;
  bool writes_f16() const override { return true; }
};

namespace ops {
Tensor resize_bilinear(Graph& g, Tensor x, int64_t oh, int64_t ow, Tensor addend = {}, const std::string& name = "");
Tensor sample_at_pixels(Graph& g, Tensor x, Tensor pixels, int64_t oh, int64_t ow, const std::string& name = "");
Tensor adaptive_avg_pool(Graph& g, Tensor x, int64_t oh, int64_t ow, const std::string& name = "");
Tensor patch_merge(Graph& g, Tensor x, const std::string& name = "");
}  // namespace ops

}  // namespace vkpose
