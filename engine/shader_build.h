// Which shader build this binary carries: a hash over every embedded SPIR-V module's name and
// words (engine/shader_registry.h), so a tuning measured with other kernels is not applied.
#pragma once
#include <string>

namespace vkpose {

// 16 hex digits (FNV-1a, 64 bit), computed once.
const std::string& shader_build_hash();

}  // namespace vkpose
