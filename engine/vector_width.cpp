#include "engine/vector_width.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <regex>

#include <pwd.h>
#include <unistd.h>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace vkpose {
namespace {

constexpr const char* kVariable = "LP_NATIVE_VECTOR_WIDTH";
constexpr uint32_t kOsxsave = 1u << 27;  // CPUID.1:ECX
constexpr uint32_t kAvx512f = 1u << 16, kAvx512dq = 1u << 17, kAvx512bw = 1u << 30, kAvx512vl = 1u << 31;  // CPUID.7.0:EBX
// XCR0: SSE (1), AVX (2), opmask (5), ZMM0-15 upper halves (6), ZMM16-31 (7).
constexpr uint64_t kAvx512State = (1u << 1) | (1u << 2) | (1u << 5) | (1u << 6) | (1u << 7);

constexpr const char* kCacheVariable = "MESA_SHADER_CACHE_DIR";

bool g_set_by_vkpose = false;
bool g_cache_set_by_vkpose = false;

bool nonempty(const char* s) { return s != nullptr && *s != '\0'; }

// The user's home from the password database: where Mesa puts its default cache without
// XDG_CACHE_HOME (it does not read $HOME); null when there is none.
const char* password_home() {
  const passwd* entry = getpwuid(getuid());  // once, before any driver thread (call_once below)
  return entry ? entry->pw_dir : nullptr;
}

}  // namespace

bool avx512_usable(const X86FeatureRegisters& r) {
  constexpr uint32_t needed = kAvx512f | kAvx512dq | kAvx512bw | kAvx512vl;
  return r.max_leaf >= 7 && (r.leaf1_ecx & kOsxsave) && (r.xcr0 & kAvx512State) == kAvx512State &&
         (r.leaf7_ebx & needed) == needed;
}

X86FeatureRegisters host_feature_registers() {
  X86FeatureRegisters r;
#if defined(__x86_64__) || defined(__i386__)
  unsigned a, b, c, d;
  r.max_leaf = __get_cpuid_max(0, nullptr);
  if (r.max_leaf >= 1 && __get_cpuid(1, &a, &b, &c, &d)) r.leaf1_ecx = c;
  if (r.max_leaf >= 7) {
    __cpuid_count(7, 0, a, b, c, d);
    r.leaf7_ebx = b;
  }
  if (r.leaf1_ecx & kOsxsave) {  // XGETBV faults unless the OS enabled XSAVE
    uint32_t lo, hi;
    __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    r.xcr0 = (uint64_t(hi) << 32) | lo;
  }
#endif
  return r;
}

std::string vector_width_to_set(const char* user_value, bool avx512) {
  return user_value == nullptr && avx512 ? "512" : "";
}

std::string shader_cache_dir_to_set(const char* width, const char* mesa_dir, const char* xdg_cache_home,
                                    const char* home) {
  if (!nonempty(width)) return "";
  if (nonempty(mesa_dir)) return std::string(mesa_dir) + "/vkpose-lavapipe-" + width + "-bits";
  std::string root;
  if (nonempty(xdg_cache_home)) root = xdg_cache_home;
  else if (nonempty(home)) root = std::string(home) + "/.cache";
  else return "";
  return root + "/vkpose/mesa-lavapipe-" + width + "-bits";
}

void choose_lavapipe_vector_width() {
  static std::once_flag once;
  std::call_once(once, [] {
    const std::string width = vector_width_to_set(std::getenv(kVariable), avx512_usable(host_feature_registers()));
    // setenv is not thread-safe: it runs once, at the first Context, before any driver thread.
    if (!width.empty()) g_set_by_vkpose = setenv(kVariable, width.c_str(), 0) == 0;
    const std::string cache = shader_cache_dir_to_set(std::getenv(kVariable), std::getenv(kCacheVariable),
                                                      std::getenv("XDG_CACHE_HOME"), password_home());
    // Mesa creates only the last folder of the path (22.3.6 disables its cache otherwise).
    std::error_code error;
    if (!cache.empty() && (std::filesystem::create_directories(cache, error) || std::filesystem::is_directory(cache, error)))
      g_cache_set_by_vkpose = setenv(kCacheVariable, cache.c_str(), 1) == 0;
  });
}

std::string shader_cache_origin() {
  const char* value = std::getenv(kCacheVariable);
  if (!value) return "Mesa's default";
  return std::string(value) + (g_cache_set_by_vkpose ? " (per vector width, set by vkpose)" : " (from the environment)");
}

std::string vector_width_origin() {
  const char* value = std::getenv(kVariable);
  if (!value) return "Mesa's default";
  return std::string(kVariable) + "=" + value + (g_set_by_vkpose ? " set by vkpose (AVX-512 host)" : " from the environment");
}

int lavapipe_vector_width(const std::string& device_name) {
  static const std::regex bits(R"(^llvmpipe \(.*, ([0-9]+) bits\)$)");
  std::smatch m;
  return std::regex_match(device_name, m, bits) ? std::atoi(m[1].str().c_str()) : 0;
}

}  // namespace vkpose
