// Kernel variants as ops choose them from DeviceCaps (never from driver ids) and from the dtypes
// of their operands, and the bindings of their read-only operands. A kernel with read-only
// operands is compiled twice from one source (shaders/read_path.glsl): reading through uniform
// texel buffers, the speed choice wherever the device allows it, and through storage buffers
// (the `.ssbo` module), for devices whose maxTexelBufferElements is smaller than an operand
// (PanVK: 65,536) or that lack the texel formats. A kernel with an fp16 operand (a tensor of
// dtype F16) runs its `.f16` module, told which bindings hold fp16 by PipelineDesc::f16_bindings;
// on the texel path an R16F/RGBA16F view widens the values on fetch. Kernels with subgroup
// operations have a `.nosubgroup` module for devices without them in compute shaders
// (shaders/subgroup_vote.glsl, normal_angles.comp).
#pragma once
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "engine/command.h"
#include "engine/kernel_preferences.h"
#include "engine/pipeline.h"
#include "engine/tensor.h"

namespace vkpose {

struct DeviceCaps;

// A read-only operand and the texel format of its view on the texel path (R32F, RGBA32F, R16F,
// RGBA16F, R32I, RGBA32UI), which sets how many texels it spans.
struct ReadOperand {
  BufferRegion region;
  VkFormat format;
};

// The view format of a float operand stored as `dtype` (F32 or F16), read `lanes` (1 or 4) at a time.
VkFormat float_texel_format(DType dtype, int lanes);
// A float operand's read: its region and the view format its dtype gives.
ReadOperand float_operand(const BufferRegion& region, DType dtype, int lanes);

// Texel when the device's kernel preferences say so, it has the texel formats (the fp16 ones for
// fp16 operands) and every operand fits maxTexelBufferElements.
ReadPath choose_read_path(const DeviceCaps& caps, const std::vector<ReadOperand>& operands);
// The same with `preferred` in place of the preferences' read path (a per-shape choice).
ReadPath choose_read_path(const DeviceCaps& caps, const std::vector<ReadOperand>& operands, ReadPath preferred);
// The read paths a tuner may choose between on the device (engine/tuning.h): both where it has
// the texel formats, storage buffers alone otherwise.
std::vector<ReadPath> read_path_candidates(const DeviceCaps& caps);

// The kernels' F16_BINDINGS for (binding, dtype) pairs: bit b where binding b holds fp16.
uint32_t f16_bindings(const std::vector<std::pair<uint32_t, DType>>& bindings);

// Whether the device has `ops` (VkSubgroupFeatureFlags) in compute shaders.
bool has_subgroup_ops(const DeviceCaps& caps, VkSubgroupFeatureFlags ops);
// Basic and arithmetic subgroup operations (subgroupMin/Max/Add) in compute shaders: whether a
// reduction kernel runs its subgroup module or its `.nosubgroup` one.
bool has_subgroup_arithmetic(const DeviceCaps& caps);

// The module of `base` for the choices: "gemm", "gemm.ssbo", "knn.ssbo.nosubgroup", "gemm.ssbo.f16"
// (the order cmake/shaders.cmake builds them in).
std::string kernel_variant(const std::string& base, ReadPath path, bool subgroups = true, bool f16 = false);
// The pipeline of `base` on `path` whose bindings of fp16 operands are `f16_mask`: its `.f16`
// module when the mask is not empty.
PipelineDesc kernel_pipeline(const std::string& base, ReadPath path, std::vector<BindingType> bindings,
                             uint32_t push_bytes, std::vector<int32_t> spec, uint32_t f16_mask, bool subgroups = true);

BindingType read_binding_type(ReadPath path);
// The binding of a read-only operand on `path` (storage buffers are bound padded to 16 bytes,
// inside the allocation, so a vec4 view covers a ragged tail).
Binding read_binding(ReadPath path, const ReadOperand& operand);

}  // namespace vkpose
