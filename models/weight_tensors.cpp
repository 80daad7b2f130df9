#include "models/weight_tensors.h"

namespace vkpose {

Tensor WeightTensors::operator()(const std::string& name) const {
  const FileTensor& t = w_.tensor(name);
  return g_.constant(name, t.shape, t.to_f32());
}

}  // namespace vkpose
