#include "models/weight_tensors.h"

#include "engine/half.h"

namespace vkpose {

Tensor weight_constant(Graph& g, const std::string& name, const Shape& shape, const std::vector<float>& values) {
  const bool weight = shape.size() >= 2 && name.size() >= 7 && name.compare(name.size() - 7, 7, ".weight") == 0;
  if (!weight || g.float_storage() == DType::F32) return g.constant(name, shape, values);
  const std::vector<uint16_t> half = to_half(values);
  return g.constant(name, {g.float_storage(), shape}, half.data());
}

Tensor WeightTensors::operator()(const std::string& name) const {
  const FileTensor& t = w_.tensor(name);
  return weight_constant(g_, name, t.shape, t.to_f32());
}

}  // namespace vkpose
