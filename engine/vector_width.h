// lavapipe's SIMD width. Mesa's lavapipe (gallivm) compiles shaders for 256-bit vectors even on
// CPUs with AVX-512 unless LP_NATIVE_VECTOR_WIDTH says otherwise, and reads that variable once,
// when the driver is loaded. On hosts whose CPU and OS support AVX-512 the engine sets it to 512
// before its first Vulkan loader call (GEMM 1024^3 65 -> 83 GFLOP/s on an AVX-512 EPYC); a value
// the user set wins, so LP_NATIVE_VECTOR_WIDTH=256 turns this off. Other drivers ignore it.
#pragma once
#include <cstdint>
#include <string>

namespace vkpose {

// The registers that decide whether AVX-512 code can run: CPUID leaf 1 ECX, CPUID leaf 7
// (subleaf 0) EBX, and XCR0 (XGETBV 0, read only when leaf 1 reports OSXSAVE).
struct X86FeatureRegisters {
  uint32_t max_leaf = 0;  // CPUID leaf 0 EAX
  uint32_t leaf1_ecx = 0;
  uint32_t leaf7_ebx = 0;
  uint64_t xcr0 = 0;
};

// True when the CPU has AVX-512 F, BW, DQ and VL (the subsets gallivm emits for 512-bit
// vectors) and the OS saves the state they use: XMM, YMM, the opmask registers and all 32 ZMM
// registers (XCR0 bits 1, 2, 5, 6, 7).
bool avx512_usable(const X86FeatureRegisters& r);
// This host's registers (all zero on a CPU that is not x86).
X86FeatureRegisters host_feature_registers();

// The LP_NATIVE_VECTOR_WIDTH value the engine sets: "512" when AVX-512 is usable and the user
// set no value (`user_value` is getenv's result), otherwise empty (leave the environment alone).
std::string vector_width_to_set(const char* user_value, bool avx512);

// Mesa's shader cache folder for this process when LP_NATIVE_VECTOR_WIDTH is `width`: one folder
// per width, because llvmpipe (Mesa 25.0.7 at least) keys its cache entries without the width and
// a shader compiled at 256 bits and loaded beside others compiled at 512 gave NaN (the Winograd
// convolution of VkTest.WinogradBandsCoverTallImages, both widths, reproduced by moving one cache
// entry). `mesa_dir` is the user's MESA_SHADER_CACHE_DIR: the folder goes inside it
// (<dir>/vkpose-lavapipe-512-bits). Otherwise it goes into <root>/vkpose/mesa-lavapipe-512-bits,
// where <root> is $XDG_CACHE_HOME or else <home>/.cache with `home` the password database's
// home, as for Mesa's own default (Mesa does not read $HOME; vkpose's own cache folder,
// engine/cache_folder.h, does, so the two differ where $HOME is not that home). Empty (leave Mesa's default) when no width is set or no folder can be named.
// Mesa adds its own subfolder inside; choose_lavapipe_vector_width creates the folder (Mesa
// creates only the last level).
std::string shader_cache_dir_to_set(const char* width, const char* mesa_dir, const char* xdg_cache_home,
                                    const char* home);

// Sets LP_NATIVE_VECTOR_WIDTH for this process as above, and Mesa's shader cache folder for the
// width in effect (MESA_SHADER_CACHE_DIR), once; call before the first Vulkan loader call (the
// Context's instance creation does).
void choose_lavapipe_vector_width();
// The folder MESA_SHADER_CACHE_DIR names for this process, and whether vkpose chose it, for
// reports: "/root/.cache/vkpose/mesa-lavapipe-512-bits (per vector width, set by vkpose)";
// "Mesa's default" when unset.
std::string shader_cache_origin();
// Where this process's LP_NATIVE_VECTOR_WIDTH came from, for reports: "LP_NATIVE_VECTOR_WIDTH=512
// set by vkpose (AVX-512 host)", "LP_NATIVE_VECTOR_WIDTH=256 from the environment" or "Mesa's
// default".
std::string vector_width_origin();

// The vector width lavapipe reports in its device name ("llvmpipe (LLVM 15.0.6, 256 bits)"):
// the width its shaders run at; 0 when the name carries none (not lavapipe).
int lavapipe_vector_width(const std::string& device_name);

}  // namespace vkpose
