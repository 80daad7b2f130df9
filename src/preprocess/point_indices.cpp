#include "src/preprocess/point_indices.h"

#include "core/error.h"
#include "models/preprocess/preprocess_graph.h"
#include "models/format/tensor_file.h"

namespace vkpose {
namespace {

std::vector<int32_t> read_indices(const TensorFile& f, const std::string& name, const Shape& shape, int64_t limit) {
  if (!f.has(name)) throw Error(f.path() + ": no tensor '" + name + "' (the index file needs every level's indices)");
  const FileTensor& t = f.get(name);
  t.expect(FileDType::I32, shape);
  std::vector<int32_t> v = t.to_i32();
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] < 0 || v[i] >= limit)
      throw Error(f.path() + ": " + name + " holds index " + std::to_string(v[i]) + " at element " + std::to_string(i) +
                  ", outside its level's 0.." + std::to_string(limit - 1));
  return v;
}

}  // namespace

PointIndices read_point_indices(const std::string& path, const ModelConfig& c) {
  const auto f = TensorFile::open(path);
  const std::vector<int64_t> n = point_level_sizes(c);
  PointIndices p;
  for (size_t i = 0; i + 1 < n.size(); ++i) {
    const std::string s = std::to_string(i);
    p.nei.push_back(read_indices(*f, "pre.cld_nei_idx" + s, {1, n[i], c.randla_k}, n[i]));
    p.sub.push_back(read_indices(*f, "pre.cld_sub_idx" + s, {1, n[i + 1], c.randla_k}, n[i]));
    p.interp.push_back(read_indices(*f, "pre.cld_interp_idx" + s, {1, n[i], 1}, n[i + 1]));
  }
  return p;
}

}  // namespace vkpose
