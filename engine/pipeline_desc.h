// What identifies a compute pipeline: its shader module, bindings, push constants and
// specialization. Kernels ask PipelineStore (engine/pipeline.h) for pipelines by this key.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

enum class BindingType : uint8_t {
  Storage,       // readonly or writeonly SSBO
  UniformTexel,  // samplerBuffer: the fastest read path on lavapipe
};

// Convention shared by every shader: specialization constant 0 is the workgroup size x
// (`layout(local_size_x_id = 0) in;`), the shader's own parameters follow from id 1.
// `shader` names an embedded module, variant included (e.g. "gemm.ssbo"; engine/ops/read_path.h).

// Specialization constant of the `f16` modules: bit b set where binding b holds fp16 values
// (shaders/read_path.glsl).
inline constexpr uint32_t kF16BindingsConstantId = 31;

struct PipelineDesc {
  std::string shader;
  std::vector<BindingType> bindings;  // binding i of set 0
  uint32_t push_constant_bytes = 0;
  std::vector<int32_t> spec;  // constants 0, 1, ...
  uint32_t f16_bindings = 0;  // constant kF16BindingsConstantId (only the `f16` modules read it)
  bool operator<(const PipelineDesc& o) const;
};

}  // namespace vkpose
