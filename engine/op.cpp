#include "engine/op.h"

#include "engine/device.h"
#include "core/error.h"

namespace vkpose {

const Pipeline& RecordContext::pipeline(const PipelineDesc& desc) {
  if (!planned) return context.pipelines().get(desc);
  planned->push_back(desc);
  return placeholders.emplace_back(Pipeline{desc});
}

void RecordContext::copy(const BufferRegion& src, const BufferRegion& dst, const std::string& what) {
  if (!planned) commands.copy(src, dst, what);
}

void RecordContext::fill_zero(const BufferRegion& dst, const std::string& what) {
  if (!planned) commands.fill_zero(dst, what);
}

void shape_error(const std::string& op, const std::string& what, const std::vector<TensorDesc>& inputs) {
  std::string got;
  for (size_t i = 0; i < inputs.size(); ++i) got += (i ? ", " : "") + inputs[i].str();
  throw Error(op + ": " + what + " (inputs: " + got + ")");
}

void expect_inputs(const std::string& op, const std::vector<TensorDesc>& inputs, size_t count) {
  if (inputs.size() != count)
    shape_error(op, "expects " + std::to_string(count) + " inputs, got " + std::to_string(inputs.size()), inputs);
}

void expect_dtype(const std::string& op, const std::vector<TensorDesc>& inputs, size_t index, DType dtype) {
  if (inputs.at(index).dtype != dtype)
    shape_error(op, "input " + std::to_string(index) + " must be " + dtype_name(dtype), inputs);
}

void expect_float(const std::string& op, const std::vector<TensorDesc>& inputs, size_t index) {
  if (!is_float(inputs.at(index).dtype)) shape_error(op, "input " + std::to_string(index) + " must be f32 or f16", inputs);
}

}  // namespace vkpose
