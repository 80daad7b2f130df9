#include "engine/shader_registry.h"

#include <string>

#include "core/error.h"

namespace vkpose {
namespace embedded {
extern const ShaderModuleData k_modules[];
extern const size_t k_module_count;
}  // namespace embedded

const ShaderModuleData& find_shader(std::string_view name) {
  for (size_t i = 0; i < embedded::k_module_count; ++i)
    if (name == embedded::k_modules[i].name) return embedded::k_modules[i];
  throw Error("shader '" + std::string(name) + "' is not embedded in this build");
}

}  // namespace vkpose
