#include "models/weight_tensors.h"

#include "core/error.h"
#include "engine/half.h"

namespace vkpose {
namespace {

// The storage of a checkpoint tensor in the graph: conv and linear weights in its float storage,
// everything else f32.
DType stored_dtype(const Graph& g, const std::string& name, const Shape& shape) {
  const bool weight = shape.size() >= 2 && name.size() >= 7 && name.compare(name.size() - 7, 7, ".weight") == 0;
  return weight ? g.float_storage() : DType::F32;
}

}  // namespace

Tensor weight_constant(Graph& g, const std::string& name, const Shape& shape, std::vector<float> values) {
  const DType dtype = stored_dtype(g, name, shape);
  if (dtype == DType::F32) return g.constant(name, shape, std::move(values));
  if (int64_t(values.size()) != numel(shape))
    throw Error("weight '" + name + "': " + std::to_string(values.size()) + " values for shape " + shape_str(shape));
  const std::vector<uint16_t> half = to_half(values);
  return g.constant(name, {dtype, shape}, half.data());
}

Tensor WeightTensors::operator()(const std::string& name) const {
  const FileTensor& t = w_.tensor(name);
  const DType dtype = stored_dtype(g_, name, t.shape);
  // The fill holds the file, so the tensor's mapped data outlive the graph's use of them.
  return g_.constant(name, {dtype, t.shape}, [file = w_.file(), src = &t, dtype](void* dst) {
    if (dtype == DType::F16) src->write_f16(static_cast<uint16_t*>(dst));
    else src->write_f32(static_cast<float*>(dst));
  });
}

}  // namespace vkpose
