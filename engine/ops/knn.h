// k nearest neighbours of point sets, and row slicing (prefix views) for point hierarchies.
#pragma once
#include "engine/graph.h"
#include "engine/op.h"

namespace vkpose {

// {support f32 [M, 3|4], query f32 [Q, 3|4]} -> i32 [Q, k]: for every query the indices of its k
// nearest support points (squared Euclidean distance over x, y, z in float32), sorted by
// increasing distance, equal distances by increasing index. A 4th column (e.g. padding) is
// ignored; [M, 4] support reads fastest. Needs k <= M <= kMaxSupport. Exact search on a uniform
// grid built on the device per run (bounding box, counting sort of the points into cells);
// passing one tensor as both support and query (self-KNN) searches in cell order, which is
// faster. Small problems use a tiled brute force.
class Knn : public Op {
 public:
  enum class Method { Auto, Grid, BruteForce };  // Auto: brute force for small problems
  static constexpr int64_t kMaxSupport = 100'000;  // bounds the fallback scan (shaders/knn.comp)
  explicit Knn(int k, Method method = Method::Auto) : k_(k), method_(method) {}
  std::string kind() const override { return "knn"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  std::vector<TensorDesc> scratch(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;

 private:
  // Auto: small problems (M·Q pairs below a threshold) run the tiled brute force.
  bool brute_force(const std::vector<TensorDesc>& in) const;
  int k_;
  Method method_;
};

// x [R, ...] -> its first `rows` rows (a copy; any dtype).
class SliceRows : public Op {
 public:
  explicit SliceRows(int64_t rows) : rows_(rows) {}
  std::string kind() const override { return "slice_rows"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>& in) const override;
  void record(RecordContext& ctx) const override;

 private:
  int64_t rows_;
};

namespace ops {
Tensor knn(Graph& g, Tensor support, Tensor query, int k, const std::string& name = "");
Tensor slice_rows(Graph& g, Tensor x, int64_t rows, const std::string& name = "");
}  // namespace ops

}  // namespace vkpose
