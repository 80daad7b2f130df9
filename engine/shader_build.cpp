#include "engine/shader_build.h"

#include <cstdio>
#include <cstring>

#include "engine/shader_registry.h"

namespace vkpose {
namespace embedded {
extern const ShaderModuleData k_modules[];
extern const size_t k_module_count;
}  // namespace embedded

namespace {
void mix(uint64_t& h, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
}
}  // namespace

const std::string& shader_build_hash() {
  static const std::string hash = [] {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < embedded::k_module_count; ++i) {
      const ShaderModuleData& m = embedded::k_modules[i];
      mix(h, m.name, std::strlen(m.name) + 1);
      mix(h, m.words, m.word_count * sizeof(uint32_t));
    }
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
    return std::string(text);
  }();
  return hash;
}

}  // namespace vkpose
