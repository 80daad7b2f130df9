#include "engine/ops/read_path.h"

#include "engine/device.h"
#include "core/error.h"

namespace vkpose {
namespace {
bool is_half_format(VkFormat f) { return f == VK_FORMAT_R16_SFLOAT || f == VK_FORMAT_R16G16B16A16_SFLOAT; }
}  // namespace

VkFormat float_texel_format(DType dtype, int lanes) {
  if (!is_float(dtype) || (lanes != 1 && lanes != 4))
    throw Error(std::string("read_path: no float view of ") + dtype_name(dtype) + " x" + std::to_string(lanes));
  if (dtype == DType::F16) return lanes == 4 ? VK_FORMAT_R16G16B16A16_SFLOAT : VK_FORMAT_R16_SFLOAT;
  return lanes == 4 ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT;
}

ReadOperand float_operand(const BufferRegion& region, DType dtype, int lanes) {
  return {region, float_texel_format(dtype, lanes)};
}

uint32_t f16_bindings(const std::vector<std::pair<uint32_t, DType>>& bindings) {
  uint32_t mask = 0;
  for (const auto& [binding, dtype] : bindings) {
    if (binding >= 31) throw Error("read_path: binding " + std::to_string(binding) + " past F16_BINDINGS");
    if (dtype == DType::F16) mask |= 1u << binding;
  }
  return mask;
}

ReadPath choose_read_path(const DeviceCaps& caps, const std::vector<ReadOperand>& operands) {
  return choose_read_path(caps, operands, caps.preferences.read_path);
}

ReadPath choose_read_path(const DeviceCaps& caps, const std::vector<ReadOperand>& operands, ReadPath preferred) {
  if (preferred == ReadPath::Storage || !caps.uniform_texel_formats) return ReadPath::Storage;
  for (const ReadOperand& o : operands) {
    if (is_half_format(o.format) && !caps.uniform_texel_formats_f16) return ReadPath::Storage;
    const uint64_t tb = texel_bytes(o.format);
    if ((o.region.size + tb - 1) / tb > caps.max_texel_buffer_elements) return ReadPath::Storage;
  }
  return ReadPath::Texel;
}

std::vector<ReadPath> read_path_candidates(const DeviceCaps& caps) {
  if (!caps.uniform_texel_formats) return {ReadPath::Storage};
  return {ReadPath::Texel, ReadPath::Storage};
}

bool has_subgroup_ops(const DeviceCaps& caps, VkSubgroupFeatureFlags ops) {
  return (caps.subgroup_stages & VK_SHADER_STAGE_COMPUTE_BIT) && (caps.subgroup_ops & ops) == ops;
}

bool has_subgroup_arithmetic(const DeviceCaps& caps) {
  return has_subgroup_ops(caps, VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
}

std::string kernel_variant(const std::string& base, ReadPath path, bool subgroups, bool f16) {
  return base + (path == ReadPath::Storage ? ".ssbo" : "") + (subgroups ? "" : ".nosubgroup") + (f16 ? ".f16" : "");
}

PipelineDesc kernel_pipeline(const std::string& base, ReadPath path, std::vector<BindingType> bindings,
                             uint32_t push_bytes, std::vector<int32_t> spec, uint32_t f16_mask, bool subgroups) {
  return {kernel_variant(base, path, subgroups, f16_mask != 0), std::move(bindings), push_bytes, std::move(spec), f16_mask};
}

BindingType read_binding_type(ReadPath path) {
  return path == ReadPath::Texel ? BindingType::UniformTexel : BindingType::Storage;
}

Binding read_binding(ReadPath path, const ReadOperand& o) {
  if (path == ReadPath::Texel) return {o.region, Access::Read, BindingType::UniformTexel, o.format};
  return {o.region.padded(16), Access::Read, BindingType::Storage};
}

}  // namespace vkpose
