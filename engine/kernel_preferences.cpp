#include "engine/kernel_preferences.h"

#include <sstream>


namespace vkpose {
namespace {

using enum GemmTileRule;
using enum ReadPath;
using enum AttentionQueries;

// One row per device class. lavapipe: operand and k/v fetches dominate, so big register tiles,
// texel reads and a window row of queries per invocation; fp16 storage measured slower there.
// From Mesa 25 a texel fetch is a function call, and wide GEMMs run faster on smaller tiles
// (engine/ops/gemm.cpp, CpuFetchCalls).
// The profiles take the kernel paths the emulated GPU drivers would take (not measured on the
// devices), but keep fp32 first: they run where they are emulated (lavapipe in CI), and their
// example must give the unprofiled pose (tests/cli/device_profiles.sh).
const KernelPreferences kClasses[] = {
    // class               GEMM tiles  reads   attention  Winograd  fp16 first
    {"lavapipe",           Cpu,        Texel,  WindowRow, true,     false},
    {"lavapipe-mesa25",    CpuFetchCalls, Texel, WindowRow, true,   false},
    {"rpi4",               Gpu,        Texel,  One,       true,     false},
    {"rpi5",               Gpu,        Texel,  One,       true,     false},
    {"mali-g610",          Gpu,        Texel,  One,       true,     false},
    {"adreno-740",         Gpu,        Texel,  One,       true,     false},
    {"jetson-orin",        Gpu,        Texel,  One,       true,     false},
    {"radv-rdna3",         Gpu,        Texel,  One,       true,     false},
    {"intel-anv",          Gpu,        Texel,  One,       true,     false},
    {"vulkan-1.1-minimum", Gpu,        Texel,  One,       true,     false},
    {"gpu",                Gpu,        Texel,  One,       true,     true},  // any other device
};

const char* name(GemmTileRule r) { return r == Cpu ? "cpu" : r == CpuFetchCalls ? "cpu, 16-row wide tiles" : "gpu"; }
const char* name(ReadPath p) { return p == Texel ? "texel buffers" : "storage buffers"; }
const char* name(AttentionQueries q) { return q == One ? "one" : "a window row"; }

}  // namespace

const KernelPreferences& kernel_preferences_of_class(const std::string& name) {
  for (const KernelPreferences& k : kClasses)
    if (k.device_class == name) return k;
  return kClasses[std::size(kClasses) - 1];
}

std::string KernelPreferences::summary() const {
  std::ostringstream s;
  s << "'" << device_class << "': GEMM tiles " << name(gemm_tile_rule);
  if (per_shape_choices()) s << " (+" << per_shape_choices() << " per-shape)";
  s << ", reads " << name(read_path) << ", attention queries per invocation " << name(attention_queries)
    << ", 3x3 convolutions " << (winograd_3x3 ? "Winograd" : "direct") << ", auto precision "
    << (fp16_storage ? "fp16 first" : "fp32 first");
  return s.str();
}

}  // namespace vkpose
