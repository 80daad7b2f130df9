#include "engine/driver_report.h"

#include <cstdio>

#include "engine/device_caps.h"
#include "engine/vector_width.h"

namespace vkpose {

std::string driver_version_string(const DeviceCaps& c) {
  const uint32_t v = c.driver_version;
  char text[64];
  if (c.driver_id == VK_DRIVER_ID_NVIDIA_PROPRIETARY) {
    // NVIDIA: 10 bits major, 8 minor, 8 secondary, 6 tertiary (535.104.05 = 535, 104, 5, 0).
    std::snprintf(text, sizeof text, "%u.%u.%02u", v >> 22, (v >> 14) & 0xff, (v >> 6) & 0xff);
    return text;
  }
  // Mesa's drivers say "Mesa X.Y.Z[-devel] [(LLVM ...)]" in driverInfo; their driverVersion does
  // not always carry it (lavapipe 22.3 reports 0.0.1).
  if (c.driver_info.rfind("Mesa ", 0) == 0) return c.driver_info.substr(0, c.driver_info.find(' ', 5));
  std::snprintf(text, sizeof text, "%u.%u.%u", VK_VERSION_MAJOR(v), VK_VERSION_MINOR(v), VK_VERSION_PATCH(v));
  return text;
}

std::string driver_description(const DeviceCaps& c) {
  std::string out = (c.driver_name.empty() ? std::string("unnamed driver") : c.driver_name) + ", " +
                    driver_version_string(c);
  if (const int bits = lavapipe_vector_width(c.name))
    out += ", " + std::to_string(bits) + "-bit vectors (" + vector_width_origin() + ")";
  return out;
}

}  // namespace vkpose
