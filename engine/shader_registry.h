// The SPIR-V modules compiled from shaders/ at build time and embedded in the binary.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace vkpose {

struct ShaderModuleData {
  const char* name;  // path under shaders/ without ".comp", '/' replaced by '_'
  const uint32_t* words;
  size_t word_count;
};

// Throws vkpose::Error naming the shader when it was not embedded.
const ShaderModuleData& find_shader(std::string_view name);

}  // namespace vkpose
