#include "engine/cache_folder.h"

#include <cstdlib>

namespace vkpose {

std::string vkpose_cache_folder() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/vkpose";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/vkpose";
  return "";
}

}  // namespace vkpose
