#include "engine/device_caps.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "engine/vector_width.h"

namespace vkpose {

const char* DeviceCaps::type_name() const {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

std::string DeviceCaps::api_version_string() const {
  return std::to_string(VK_API_VERSION_MAJOR(api_version)) + "." +
         std::to_string(VK_API_VERSION_MINOR(api_version)) + "." +
         std::to_string(VK_API_VERSION_PATCH(api_version));
}

std::string DeviceCaps::summary() const {
  std::ostringstream s;
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  s << "device " << index << ": " << name << " (" << type_name() << ")\n";
  if (!profile.empty())
    s << "  emulating device profile '" << profile << "': limits, features and budgets below are its\n";
  s << "  Vulkan " << api_version_string() << ", driver " << driver_name << " " << driver_info
    << " (id " << int(driver_id) << ")\n"
    << "  driver: " << driver_description() << "\n"
    << "  device-local memory: " << (device_local_bytes >> 20) << " MiB\n"
    << "  max storage buffer range: " << (max_storage_buffer_range >> 20) << " MiB, max texel buffer elements: "
    << max_texel_buffer_elements << "\n"
    << "  workgroup: " << max_workgroup_invocations << " invocations, shared memory " << max_shared_memory
    << " B, push constants " << max_push_constants_size << " B\n"
    << "  subgroup size " << subgroup_size << ", ops:" << ((subgroup_ops & VK_SUBGROUP_FEATURE_BASIC_BIT) ? " basic" : "")
    << ((subgroup_ops & VK_SUBGROUP_FEATURE_VOTE_BIT) ? " vote" : "")
    << ((subgroup_ops & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT) ? " arithmetic" : "")
    << ((subgroup_ops & VK_SUBGROUP_FEATURE_BALLOT_BIT) ? " ballot" : "")
    << ((subgroup_ops & VK_SUBGROUP_FEATURE_SHUFFLE_BIT) ? " shuffle" : "")
    << " (in compute shaders: " << yes(subgroup_stages & VK_SHADER_STAGE_COMPUTE_BIT) << ")\n"
    << "  per shader: " << max_per_stage_storage_buffers << " storage buffers, " << max_per_stage_sampled_images
    << " sampled images / texel buffers, " << max_per_stage_resources << " resources; texel buffer formats: "
    << yes(uniform_texel_formats) << "\n"
    << "  16-bit storage: " << yes(storage_buffer_16bit) << ", fp16 texel formats: " << yes(uniform_texel_formats_f16)
    << ", fp16 arithmetic: " << yes(shader_float16)
    << ", int8: " << yes(shader_int8) << "\n"
    << "  descriptors per stage: " << max_per_stage_storage_buffers << " storage buffers, "
    << max_per_stage_sampled_images << " sampled images; " << max_bound_descriptor_sets << " sets\n"
    << "  memory budget: " << (memory_budget_bytes ? std::to_string(memory_budget_bytes >> 20) + " MiB" : "all")
    << ", submission budget: "
    << (submission_budget_ms > 0 ? std::to_string(int(submission_budget_ms)) + " ms at " +
                                       std::to_string(int(work_gflops)) + " GFLOP/s, " +
                                       std::to_string(int(work_gbytes_per_s)) + " GB/s"
                                 : std::string("none"))
    << "\n"
    << "  timestamps: " << yes(timestamps);
  if (timestamps) s << " (period " << timestamp_period_ns << " ns, " << timestamp_valid_bits << " bits)";
  s << "\n  kernel preferences " << preferences.summary();
  s << "\n";
  return s.str();
}

bool DeviceCaps::within(const DeviceCaps& d) const {
  auto subset = [](uint64_t a, uint64_t b) { return (a & ~b) == 0; };
  bool ok = api_version <= d.api_version && max_storage_buffer_range <= d.max_storage_buffer_range &&
            max_texel_buffer_elements <= d.max_texel_buffer_elements &&
            max_push_constants_size <= d.max_push_constants_size && max_shared_memory <= d.max_shared_memory &&
            max_workgroup_invocations <= d.max_workgroup_invocations &&
            max_per_stage_storage_buffers <= d.max_per_stage_storage_buffers &&
            max_per_stage_sampled_images <= d.max_per_stage_sampled_images &&
            max_per_stage_resources <= d.max_per_stage_resources && subset(subgroup_ops, d.subgroup_ops) &&
            subset(subgroup_stages, d.subgroup_stages) && (!storage_buffer_16bit || d.storage_buffer_16bit) &&
            (!shader_float16 || d.shader_float16) && (!shader_int8 || d.shader_int8) &&
            (!shader_int16 || d.shader_int16) && (!shader_int64 || d.shader_int64) &&
            (!shader_float64 || d.shader_float64) && (!uniform_texel_formats || d.uniform_texel_formats) &&
         (!uniform_texel_formats_f16 || d.uniform_texel_formats_f16);
  for (int i = 0; i < 3; ++i)
    ok = ok && max_workgroup_count[i] <= d.max_workgroup_count[i] && max_workgroup_size[i] <= d.max_workgroup_size[i];
  return ok;
}

std::string DeviceCaps::driver_version_string() const {
  const uint32_t v = driver_version;
  char text[64];
  if (driver_id == VK_DRIVER_ID_NVIDIA_PROPRIETARY) {
    // NVIDIA: 10 bits major, 8 minor, 8 secondary, 6 tertiary (535.104.05 = 535, 104, 5, 0).
    std::snprintf(text, sizeof text, "%u.%u.%02u", v >> 22, (v >> 14) & 0xff, (v >> 6) & 0xff);
    return text;
  }
  // Mesa's drivers say "Mesa X.Y.Z[-devel] [(LLVM ...)]" in driverInfo; their driverVersion does
  // not always carry it (lavapipe 22.3 reports 0.0.1).
  if (driver_info.rfind("Mesa ", 0) == 0) return driver_info.substr(0, driver_info.find(' ', 5));
  std::snprintf(text, sizeof text, "%u.%u.%u", VK_VERSION_MAJOR(v), VK_VERSION_MINOR(v), VK_VERSION_PATCH(v));
  return text;
}

std::string DeviceCaps::driver_description() const {
  std::string out = (driver_name.empty() ? std::string("unnamed driver") : driver_name) + ", " +
                    driver_version_string();
  if (const int bits = lavapipe_vector_width(name))
    out += ", " + std::to_string(bits) + "-bit vectors (" + vector_width_origin() + ")";
  return out;
}

int DeviceCaps::mesa_major() const {
  if (driver_info.rfind("Mesa ", 0) != 0) return 0;
  return std::atoi(driver_info.c_str() + 5);
}

KernelPreferences kernel_preferences_for(const DeviceCaps& caps) {
  if (!caps.profile.empty()) return kernel_preferences_of_class(caps.profile);
  if (caps.driver_id == VK_DRIVER_ID_MESA_LLVMPIPE)
    return kernel_preferences_of_class(caps.mesa_major() >= 25 ? "lavapipe-mesa25" : "lavapipe");
  return kernel_preferences_of_class("gpu");
}

}  // namespace vkpose
