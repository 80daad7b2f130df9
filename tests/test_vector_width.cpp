// lavapipe's vector width (engine/vector_width.*): the AVX-512 decision on given CPUID/XGETBV
// registers, the rule that a user's LP_NATIVE_VECTOR_WIDTH wins, the width read back from the
// device name; and the driver versions reports print (engine/device_caps.*).
#include <gtest/gtest.h>

#include "engine/device.h"
#include "engine/device_caps.h"
#include "engine/vector_width.h"

namespace vkpose {
namespace {

// An AVX-512 host as CPUID and XGETBV report it (Skylake-X and later, Zen 4).
X86FeatureRegisters avx512_host() {
  X86FeatureRegisters r;
  r.max_leaf = 0x10;
  r.leaf1_ecx = (1u << 27) | (1u << 28);                                // OSXSAVE, AVX
  r.leaf7_ebx = (1u << 5) | (1u << 16) | (1u << 17) | (1u << 30) | (1u << 31);  // AVX2, F, DQ, BW, VL
  r.xcr0 = 0xE7;                                                        // x87, SSE, AVX, opmask, ZMM
  return r;
}

TEST(VectorWidth, Avx512NeedsTheCpuFeaturesAndTheOsState) {
  EXPECT_TRUE(avx512_usable(avx512_host()));
  X86FeatureRegisters r = avx512_host();
  r.xcr0 = 0x07;  // an AVX2 host, or an OS that does not save ZMM state
  EXPECT_FALSE(avx512_usable(r));
  for (int bit : {5, 6, 7}) {  // opmask, ZMM0-15 upper halves, ZMM16-31: each one needed
    r = avx512_host();
    r.xcr0 &= ~(uint64_t(1) << bit);
    EXPECT_FALSE(avx512_usable(r)) << "XCR0 bit " << bit;
  }
  r = avx512_host();
  r.leaf1_ecx &= ~(1u << 27);  // no OSXSAVE: XCR0 is not readable, whatever it says
  EXPECT_FALSE(avx512_usable(r));
  for (int bit : {16, 17, 30, 31}) {  // F, DQ, BW, VL: each one needed
    r = avx512_host();
    r.leaf7_ebx &= ~(1u << bit);
    EXPECT_FALSE(avx512_usable(r)) << "CPUID.7 EBX bit " << bit;
  }
  r = avx512_host();
  r.max_leaf = 6;  // leaf 7 absent: its register is not the CPU's
  EXPECT_FALSE(avx512_usable(r));
  EXPECT_FALSE(avx512_usable(X86FeatureRegisters{}));  // not x86
}

TEST(VectorWidth, TheUsersValueWins) {
  EXPECT_EQ(vector_width_to_set(nullptr, true), "512");
  EXPECT_EQ(vector_width_to_set("256", true), "");  // LP_NATIVE_VECTOR_WIDTH=256 turns it off
  EXPECT_EQ(vector_width_to_set("128", true), "");
  EXPECT_EQ(vector_width_to_set("", true), "");  // set, even if empty: the user's
  EXPECT_EQ(vector_width_to_set(nullptr, false), "");  // no AVX-512: Mesa's default
}

// Mesa's shader cache gets a folder per width (llvmpipe's keys leave the width out).
TEST(VectorWidth, MesasShaderCacheHasAFolderPerWidth) {
  EXPECT_EQ(shader_cache_dir_to_set("512", nullptr, "/x/cache", "/home/u"), "/x/cache/vkpose/mesa-lavapipe-512-bits");
  EXPECT_EQ(shader_cache_dir_to_set("256", nullptr, "/x/cache", "/home/u"), "/x/cache/vkpose/mesa-lavapipe-256-bits");
  EXPECT_EQ(shader_cache_dir_to_set("256", nullptr, nullptr, "/home/u"), "/home/u/.cache/vkpose/mesa-lavapipe-256-bits");
  EXPECT_EQ(shader_cache_dir_to_set("256", nullptr, "", "/home/u"), "/home/u/.cache/vkpose/mesa-lavapipe-256-bits");
  // The user's MESA_SHADER_CACHE_DIR holds the folder.
  EXPECT_EQ(shader_cache_dir_to_set("512", "/fast/mesa", "/x/cache", "/home/u"), "/fast/mesa/vkpose-lavapipe-512-bits");
  EXPECT_EQ(shader_cache_dir_to_set(nullptr, nullptr, "/x/cache", "/home/u"), "");  // no width set: Mesa's default
  EXPECT_EQ(shader_cache_dir_to_set("", nullptr, "/x/cache", "/home/u"), "");
  EXPECT_EQ(shader_cache_dir_to_set("512", nullptr, nullptr, nullptr), "");  // nowhere to put it
}

TEST(VectorWidth, ReadFromLavapipesDeviceName) {
  EXPECT_EQ(lavapipe_vector_width("llvmpipe (LLVM 15.0.6, 256 bits)"), 256);
  EXPECT_EQ(lavapipe_vector_width("llvmpipe (LLVM 19.1.7, 512 bits)"), 512);
  EXPECT_EQ(lavapipe_vector_width("NVIDIA H100 80GB HBM3"), 0);
  EXPECT_EQ(lavapipe_vector_width("llvmpipe"), 0);
}

TEST(DriverReport, DecodesEachVendorsVersionPacking) {
  DeviceCaps mesa;
  mesa.driver_name = "llvmpipe";
  mesa.driver_info = "Mesa 22.3.6 (LLVM 15.0.6)";
  mesa.driver_id = VK_DRIVER_ID_MESA_LLVMPIPE;
  mesa.driver_version = 1;  // what lavapipe 22.3 reports: the version is in driverInfo
  mesa.name = "llvmpipe (LLVM 15.0.6, 256 bits)";
  EXPECT_EQ(mesa.driver_version_string(), "Mesa 22.3.6");
  EXPECT_EQ(mesa.driver_description().rfind("llvmpipe, Mesa 22.3.6, 256-bit vectors (", 0), 0u) << mesa.driver_description();
  mesa.driver_info = "Mesa 25.1.0-devel (git-0123abc)";
  EXPECT_EQ(mesa.driver_version_string(), "Mesa 25.1.0-devel");

  DeviceCaps nvidia;
  nvidia.driver_name = "NVIDIA";
  nvidia.driver_info = "535.104.05";
  nvidia.driver_id = VK_DRIVER_ID_NVIDIA_PROPRIETARY;
  nvidia.driver_version = (535u << 22) | (104u << 14) | (5u << 6);
  nvidia.name = "NVIDIA H100 80GB HBM3";
  EXPECT_EQ(nvidia.driver_version_string(), "535.104.05");
  EXPECT_EQ(nvidia.driver_description(), "NVIDIA, 535.104.05");  // no vector width off lavapipe

  DeviceCaps other;
  other.driver_name = "SwiftShader driver";
  other.driver_info = "";
  other.driver_id = VK_DRIVER_ID_GOOGLE_SWIFTSHADER;
  other.driver_version = VK_MAKE_VERSION(5, 0, 0);
  EXPECT_EQ(other.driver_version_string(), "5.0.0");
}

}  // namespace
}  // namespace vkpose
