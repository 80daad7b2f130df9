#include "engine/pipeline_desc.h"

#include <tuple>

namespace vkpose {

bool PipelineDesc::operator<(const PipelineDesc& o) const {
  return std::tie(shader, bindings, push_constant_bytes, spec, f16_bindings) <
         std::tie(o.shader, o.bindings, o.push_constant_bytes, o.spec, o.f16_bindings);
}

}  // namespace vkpose
