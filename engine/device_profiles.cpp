#include "engine/device_profiles.h"

#include <algorithm>

#include "engine/device_caps.h"
#include "core/error.h"

namespace vkpose {
namespace {

constexpr uint64_t kMiB = 1ull << 20, kGiB = 1ull << 30;
constexpr VkSubgroupFeatureFlags kBasic = VK_SUBGROUP_FEATURE_BASIC_BIT;
constexpr VkSubgroupFeatureFlags kMostOps =
    VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_VOTE_BIT | VK_SUBGROUP_FEATURE_ARITHMETIC_BIT |
    VK_SUBGROUP_FEATURE_BALLOT_BIT | VK_SUBGROUP_FEATURE_SHUFFLE_BIT | VK_SUBGROUP_FEATURE_SHUFFLE_RELATIVE_BIT |
    VK_SUBGROUP_FEATURE_CLUSTERED_BIT | VK_SUBGROUP_FEATURE_QUAD_BIT;
constexpr VkShaderStageFlags kComputeFragment = VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;

// Where a number comes from is written beside it. "mesa:" paths are Mesa's main branch (read in
// Dec 2026); "spec" is the Vulkan specification's Required Limits table; "lower bound" marks a
// number not read from the driver, chosen at or below what the driver reports (no kernel binds
// more than 8 buffers, so such a descriptor limit never decides anything). The work rates are
// not measured: a tenth of the published fp32 peak (bandwidth: about half the memory's peak), so
// that the estimate errs towards more, shorter submissions.
const std::vector<DeviceProfile> kProfiles = {
    {
        .name = "rpi4",
        .device = "Raspberry Pi 4, Broadcom V3D 4.2, Mesa 22.3 V3DV (Debian 12)",
        .note = "16 KiB shared memory, 256 invocations, basic subgroup ops only, no fp16 arithmetic",
        .api_version = VK_API_VERSION_1_2,  // V3DV_API_VERSION: 1.2 in Mesa 22-23.2 (Raspberry Pi OS bookworm), 1.3 later
        .max_storage_buffer_range = 1ull << 30,  // mesa:src/broadcom/vulkan/v3dv_device.c maxStorageBufferRange = V3D_MAX_BUFFER_RANGE (v3d_limits.h, 1 << 30)
        .max_texel_buffer_elements = 1ull << 28,  // v3dv_device.c maxTexelBufferElements
        .max_push_constants_size = 128,           // v3dv_device.c maxPushConstantsSize = MAX_PUSH_CONSTANTS_SIZE: 128 bytes up to Mesa 24.3 (issue 25; the 22.x v3dv_device.c read; 256 later)
        .max_shared_memory = 16 * 1024,           // v3dv_device.c maxComputeSharedMemorySize = V3D_MAX_COMPUTE_SHARED_MEMORY_SIZE (16 KiB; also ncnn benchmark/README on RPi 5)
        .max_workgroup_invocations = 256,         // v3dv_device.c maxComputeWorkGroupInvocations = V3D_MAX_CSD_WG_SIZE (mesa:src/broadcom/common/v3d_limits.h: 256)
        .max_workgroup_count = {65535, 65535, 65535},  // v3dv_device.c maxComputeWorkGroupCount = V3D_MAX_CSD_WG_COUNT (16-bit CSD fields; from memory, not re-read)
        .max_workgroup_size = {256, 256, 256},         // v3dv_device.c maxComputeWorkGroupSize = V3D_MAX_CSD_WG_SIZE
        .max_per_stage_storage_buffers = 8,            // v3dv_limits.h MAX_STORAGE_BUFFERS
        .max_per_stage_sampled_images = 16,            // v3dv_limits.h MAX_SAMPLED_IMAGES
        .max_bound_descriptor_sets = 16,               // v3dv_limits.h MAX_SETS
        .subgroup_size = 16,                           // v3dv_device.c subgroupSize = V3D_CHANNELS
        .subgroup_ops = kBasic,                        // v3dv_device.c (22.x) subgroupSupportedOperations = VK_SUBGROUP_FEATURE_BASIC_BIT
        .subgroup_stages = VK_SHADER_STAGE_COMPUTE_BIT,  // v3dv_device.c (22.x) subgroupSupportedStages = VK_SHADER_STAGE_COMPUTE_BIT
        .storage_buffer_16bit = true,                  // v3dv_device.c (22.x) vk11 storageBuffer16BitAccess = true
        .shader_float16 = false,                       // v3dv_device.c (22.x): no shaderFloat16 in vk12 (also ncnn benchmark/README)
        .shader_int8 = false,                          // v3dv_device.c (22.x): no shaderInt8 in vk12 (8-bit storage only)
        .shader_int16 = false,                         // v3dv_device.c (22.x) shaderInt16 = false
        .shader_int64 = false,                         // v3dv_device.c (22.x) shaderInt64 = false
        .shader_float64 = false,                       // v3dv_device.c (22.x) shaderFloat64 = false
        .timestamps = true,                            // v3dv_device.c (22.x) timestampComputeAndGraphics = true (CPU-side, period = CLOCK_MONOTONIC resolution)
        .verified = true,
        .memory_budget_bytes = 1 * kGiB,               // a quarter of the 4 GB board's RAM (GPU memory is system RAM)
        .submission_budget_ms = 250,                   // linux drivers/gpu/drm/v3d/v3d_sched.c: 500 ms job timeout; half of it
        .work_gflops = 3,                              // about 32 GFLOP/s peak (8 QPUs x 4 lanes x 2 x 500 MHz)
        .work_gbytes_per_s = 2,
    },
    {
        .name = "rpi5",
        .device = "Raspberry Pi 5, Broadcom V3D 7.1, Mesa 24.1-24.3 V3DV",
        .note = "as rpi4 (same driver limits) with vote/ballot/shuffle subgroups, a faster GPU and 8 GB",
        .api_version = VK_API_VERSION_1_2,  // Vulkan 1.2.x in the distributed-llama #259 log (docs anchors 3.4)
        .max_storage_buffer_range = 1ull << 30,  // v3dv_device.c, as rpi4
        .max_texel_buffer_elements = 1ull << 28,
        .max_push_constants_size = 128,  // 128 bytes up to Mesa 24.3 (issue 25), as rpi4
        .max_shared_memory = 16 * 1024,  // 16 KiB (ncnn benchmark/README, V3D 7.1.7)
        .max_workgroup_invocations = 256,
        .max_workgroup_count = {65535, 65535, 65535},
        .max_workgroup_size = {256, 256, 256},
        .max_per_stage_storage_buffers = 8,
        .max_per_stage_sampled_images = 16,
        .max_bound_descriptor_sets = 16,
        .subgroup_size = 16,    // ncnn benchmark/README: subgroup 16
        // Mesa 24.1 adds vote, ballot and shuffle on V3D 7.1, 25.3 arithmetic (issue 25; not read in
        // the driver's source): 24.1-24.3 has the first three and not the last.
        .subgroup_ops = kBasic | VK_SUBGROUP_FEATURE_VOTE_BIT | VK_SUBGROUP_FEATURE_BALLOT_BIT | VK_SUBGROUP_FEATURE_SHUFFLE_BIT,
        .subgroup_stages = VK_SHADER_STAGE_COMPUTE_BIT,  // as rpi4 (v3dv_device.c 22.x; later versions not read)
        .storage_buffer_16bit = true,  // fp16 storage yes (ncnn benchmark/README)
        .shader_float16 = false,       // fp16 arithmetic no (ncnn benchmark/README)
        .shader_int8 = false,          // as rpi4 (v3dv_device.c 22.x; later versions not read)
        .shader_int16 = false,
        .shader_int64 = false,
        .shader_float64 = false,
        .timestamps = true,
        .verified = true,
        .memory_budget_bytes = 2 * kGiB,  // a quarter of the 8 GB board's RAM
        .submission_budget_ms = 250,      // v3d_sched.c 500 ms job timeout; half of it
        .work_gflops = 7,                 // about 77 GFLOP/s peak (12 QPUs at 800 MHz)
        .work_gbytes_per_s = 4,
    },
    {
        .name = "mali-g610",
        .device = "Arm Mali-G610 MC4 (RK3588), Mesa 25.0 PanVK (Valhall, v10) on the panthor kernel driver",
        .note = "65,536 texels per texel buffer (storage-buffer reads), 32 KiB shared memory, no timestamps",
        .api_version = VK_API_VERSION_1_1,  // conservative: PanVK advertised 1.0/1.1 before Mesa 25 (newer: 1.4)
        .max_storage_buffer_range = 0xFFFFFFFFull,  // mesa:src/panfrost/vulkan/panvk_vX_physical_device.c maxStorageBufferRange = UINT32_MAX
        .max_texel_buffer_elements = 65536,         // 1 << 16 in PanVK of Mesa 24.3-25.x (issue 25); the Mesa 26 file read has PAN_ARCH >= 9 ? 1 << 27 : 1 << 16
        .max_push_constants_size = 128,             // panvk_cmd_push_constant.h (2024) MAX_PUSH_CONSTANTS_SIZE 128; the Mesa 26 physical-device file has 256
        .max_shared_memory = 32 * 1024,             // same file: maxComputeSharedMemorySize (capped to 32K)
        .max_workgroup_invocations = 512,           // same file: kmod max_threads_per_wg; 512 is a lower bound for Valhall (not read from a G610)
        .max_workgroup_count = {65535, 65535, 65535},  // same file: maxComputeWorkGroupCount
        .max_workgroup_size = {512, 512, 512},         // = max_threads_per_wg (lower bound as above)
        .max_per_stage_storage_buffers = 64,           // lower bound (MAX_PER_STAGE_STORAGE_BUFFERS not read)
        .max_per_stage_sampled_images = 64,            // lower bound
        .max_bound_descriptor_sets = 4,                // spec minimum (MAX_SETS not read)
        .subgroup_size = 16,                           // same file: pan_subgroup_size(v10)
        .subgroup_ops = kMostOps,                      // same file: subgroupSupportedOperations (plus rotate)
        .subgroup_stages = kComputeFragment,           // same file: subgroupSupportedStages
        .storage_buffer_16bit = true,    // same file: storageBuffer16BitAccess = true
        .shader_float16 = true,          // same file: shaderFloat16 = PAN_ARCH >= 10 (off here: API 1.1)
        .shader_int8 = true,             // same file: shaderInt8 = true (off here: API 1.1)
        .shader_int16 = true,            // same file: shaderInt16 = true
        .shader_int64 = true,            // same file: shaderInt64 = true
        .shader_float64 = false,         // same file: shaderFloat64 = false
        .timestamps = false,             // same file (Mesa 26): timestampComputeAndGraphics = PAN_ARCH >= 10 && gpu_can_query_timestamp; 25.0 not read, so none
        .verified = true,
        .memory_budget_bytes = 2 * kGiB,  // a quarter of an 8 GB RK3588 board
        // linux drivers/gpu/drm/panthor/panthor_sched.c JOB_TIMEOUT_MS = 5000; the firmware's
        // progress timeout (panthor_fw.c PROGRESS_TIMEOUT_CYCLES = 5 * 500 * 1024 * 1024, 2.6 s at
        // 1 GHz) is shorter: well under it.
        .submission_budget_ms = 1000,
        .work_gflops = 40,                // about 500 GFLOP/s peak (4 cores at 1 GHz)
        .work_gbytes_per_s = 10,
    },
    {
        .name = "adreno-740",
        .device = "Qualcomm Adreno 740 (Snapdragon 8 Gen 2), Mesa Turnip",
        .note = "wave 64/128 subgroups, msm hang check",
        // Turnip read in two stored versions: an older src/freedreno/vulkan/tu_device.cc with tu_private.h
        // (openbsd/xenocara lib/mesa), and a recent tu_device.cc with tu_common.h. Where they differ the
        // smaller number is kept, so the profile holds for both.
        .api_version = VK_API_VERSION_1_3,  // tu_device.cc apiVersion: TU_API_VERSION on chip >= 7; 1.3 in the older file, 1.4 in the recent one; 1.3 kept
        .max_storage_buffer_range = 1ull << 27,   // tu_common.h (recent) MAX_STORAGE_BUFFER_RANGE (1u << 27); the older tu_private.h had 0x20000000
        .max_texel_buffer_elements = 1ull << 27,  // tu_device.cc maxTexelBufferElements = 128 * 1024 * 1024 (older) / tu_common.h MAX_TEXEL_ELEMENTS (1u << 27) (recent)
        .max_push_constants_size = 128,           // tu_private.h (older) MAX_PUSH_CONSTANTS_SIZE 128; the recent tu_common.h value not read
        .max_shared_memory = 32 * 1024,           // tu_device.cc maxComputeSharedMemorySize = 32768 (older) / info->cs_shared_mem_size (recent; freedreno_devices.py a7xx entries seen give 32 * 1024, the A740 entry itself not read)
        .max_workgroup_invocations = 2048,        // tu_device.cc maxComputeWorkGroupInvocations = 2048 (older) / threadsize_base * 2 * max_waves with double threadsize (recent: 64 * 2 * 16)
        .max_workgroup_count = {65535, 65535, 65535},  // tu_device.cc maxComputeWorkGroupCount = {65535, 65535, 65535}
        .max_workgroup_size = {1024, 1024, 1024},      // tu_device.cc maxComputeWorkGroupSize = 1024 each (not a702)
        .max_per_stage_storage_buffers = 64,  // lower bound: tu_device.cc maxPerStageDescriptorStorageBuffers = max_descriptor_set_size = MAX_SET_SIZE / (4 * A6XX_TEX_CONST_DWORDS); MAX_SET_SIZE not found in the stored source
        .max_per_stage_sampled_images = 64,   // lower bound: same max_descriptor_set_size as above
        .max_bound_descriptor_sets = 4,       // lower bound: tu_device.cc maxBoundDescriptorSets = MAX_SETS (older) / usable_sets = info->props.max_sets - 1 with the reserved set (recent); neither number found in the stored source
        .subgroup_size = 128,                 // tu_device.cc subgroupSize = 128 (older; threadsize_base * 2)
        .subgroup_ops = kMostOps & ~VkSubgroupFeatureFlags{VK_SUBGROUP_FEATURE_CLUSTERED_BIT},  // tu_device.cc subgroupSupportedOperations: basic, vote, ballot, shuffle, shuffle-relative, arithmetic, + quad with has_getfiberid; clustered only in the recent file
        .subgroup_stages = kComputeFragment,  // tu_device.cc subgroupSupportedStages = compute, + ALL_GRAPHICS with has_getfiberid
        .storage_buffer_16bit = true,         // not found in the stored source (recent tu_device.cc reads info->props.storage_16bit; A740 value not read)
        .shader_float16 = true,               // tu_device.cc (older) shaderFloat16 = true
        // The next five not re-read in the stored Turnip source (from memory of tu_device.cc);
        // where unsure, the smaller choice.
        .shader_int8 = true,                  // KHR_shader_float16_int8 (from memory)
        .shader_int16 = true,                 // from memory
        .shader_int64 = false,                // from memory: true only in recent Turnip; the smaller kept
        .shader_float64 = false,              // no fp64 on Adreno (from memory)
        .timestamps = true,                   // from memory
        .verified = true,
        .memory_budget_bytes = 2 * kGiB,  // a share of an 8-12 GB phone
        .submission_budget_ms = 250,      // linux drivers/gpu/drm/msm/msm_gpu.h DRM_MSM_HANGCHECK_DEFAULT_PERIOD 500 ms; half of it
        .work_gflops = 150,               // about 2 TFLOP/s peak
        .work_gbytes_per_s = 25,
    },
    {
        .name = "jetson-orin",
        .device = "NVIDIA Jetson AGX Orin 32 GB (Ampere GA10B), NVIDIA proprietary driver",
        .note = "desktop-class limits, 48 KiB shared memory, unified memory",
        .api_version = VK_API_VERSION_1_3,         // not found in the stored source; from memory of JetPack 6 gpuinfo.org reports
        .max_storage_buffer_range = 0xFFFFFFFFull,  // not found in the stored source; from memory of NVIDIA Linux gpuinfo.org reports (4294967295)
        .max_texel_buffer_elements = 1ull << 27,    // not found in the stored source; from memory of NVIDIA gpuinfo.org reports (134217728)
        // Jetson: no NVIDIA report (gpuinfo.org, vulkaninfo) is in the stored corpus; every limit below is
        // not found in the stored source and rests on memory of NVIDIA's desktop/Jetson driver reports.
        .max_push_constants_size = 256,  // not found in the stored source; NVIDIA reports 256 (from memory)
        .max_shared_memory = 48 * 1024,  // not found in the stored source; 49152 on NVIDIA Vulkan drivers (from memory)
        .max_workgroup_invocations = 1024,                  // not found in the stored source; from memory
        .max_workgroup_count = {2147483647, 65535, 65535},  // not found in the stored source; from memory
        .max_workgroup_size = {1024, 1024, 64},             // not found in the stored source; from memory
        .max_per_stage_storage_buffers = 64,  // lower bound, not found in the stored source (NVIDIA reports far more)
        .max_per_stage_sampled_images = 64,   // lower bound, not found in the stored source
        .max_bound_descriptor_sets = 8,       // lower bound, not found in the stored source (NVIDIA reports 32, from memory)
        .subgroup_size = 32,                  // not found in the stored source; the NVIDIA warp size
        .subgroup_ops = kMostOps,             // not found in the stored source; from memory
        .subgroup_stages = VK_SHADER_STAGE_ALL,  // not found in the stored source; from memory
        .storage_buffer_16bit = true,  // not found in the stored source; from memory
        .shader_float16 = true,        // not found in the stored source; from memory
        .shader_int8 = true,           // not found in the stored source; from memory
        .shader_int16 = true,          // not found in the stored source; from memory
        .shader_int64 = true,          // not found in the stored source; from memory
        .shader_float64 = true,        // not found in the stored source; from memory
        .timestamps = true,            // not found in the stored source; from memory
        .verified = false,             // no number above was read from a driver or a report
        .memory_budget_bytes = 8 * kGiB,  // a quarter of the 32 GB unified memory
        .submission_budget_ms = 1000,     // no documented compute watchdog on L4T; the 2 s desktop figure, halved
        .work_gflops = 500,               // about 5.3 TFLOP/s peak (2048 cores at 1.3 GHz)
        .work_gbytes_per_s = 100,         // 204 GB/s LPDDR5
    },
    {
        .name = "radv-rdna3",
        .device = "AMD Radeon RX 7900 XTX (RDNA3, Navi 31), Mesa RADV",
        .note = "desktop-class limits, 64 KiB shared memory",
        // RADV read in the stored src/amd/vulkan/radv_physical_device.c and radv_constants.h
        // (openbsd/xenocara lib/mesa, a Mesa 23.3/24.0-era copy).
        .api_version = VK_API_VERSION_1_3,           // radv_physical_device.c apiVersion = RADV_API_VERSION; its value not found in the stored source (1.3 before Mesa 25, from memory)
        .max_storage_buffer_range = 0xFFFFFFFFull,   // radv_physical_device.c maxStorageBufferRange = UINT32_MAX
        .max_texel_buffer_elements = 0xFFFFFFFFull,  // radv_physical_device.c maxTexelBufferElements = UINT32_MAX
        .max_push_constants_size = 256,              // radv_constants.h MAX_PUSH_CONSTANTS_SIZE 256
        .max_shared_memory = 64 * 1024,              // radv_physical_device.c maxComputeSharedMemorySize = max_shared_size = 65536 on gfx_level >= GFX7
        .max_workgroup_invocations = 1024,           // radv_physical_device.c maxComputeWorkGroupInvocations = 1024
        .max_workgroup_count = {65535, 65535, 65535},  // radv_physical_device.c maxComputeWorkGroupCount = {65535, 65535, 65535}
        .max_workgroup_size = {1024, 1024, 1024},      // radv_physical_device.c maxComputeWorkGroupSize = {1024, 1024, 1024}
        // radv_physical_device.c maxPerStageDescriptor{StorageBuffers,SampledImages} = radv_max_descriptor_set_size()
        // = ((1 << 31) - 16 * MAX_DYNAMIC_BUFFERS (24) - MAX_INLINE_UNIFORM_BLOCK_SIZE (4 MiB) * MAX_INLINE_UNIFORM_BLOCK_COUNT (64))
        //   / (32 + 32 + 32 + 64 + 64) = 8388606 with radv_constants.h of that version
        .max_per_stage_storage_buffers = 8388606,
        .max_per_stage_sampled_images = 8388606,
        .max_bound_descriptor_sets = 32,      // radv_physical_device.c maxBoundDescriptorSets = MAX_SETS (radv_constants.h: 32)
        .subgroup_size = 64,                  // radv_physical_device.c subgroupSize = RADV_SUBGROUP_SIZE (radv_constants.h: 64)
        .subgroup_ops = kMostOps,             // radv_physical_device.c subgroupSupportedOperations: basic, vote, arithmetic, ballot, clustered, quad, shuffle, shuffle-relative
        .subgroup_stages = VK_SHADER_STAGE_ALL,  // radv_physical_device.c subgroupSupportedStages = ALL_GRAPHICS | COMPUTE (+ mesh/task, RT)
        .storage_buffer_16bit = true,         // not found in the stored source (feature table not read)
        .shader_float16 = true,               // not found in the stored source (radv fp16 float controls follow rad_info.has_packed_math_16bit, true on RDNA3)
        .shader_int8 = true,                  // not re-read (radv_physical_device.c feature table; from memory)
        .shader_int16 = true,                 // not re-read (from memory)
        .shader_int64 = true,                 // not re-read (from memory)
        .shader_float64 = true,               // not re-read (from memory)
        .timestamps = true,                   // not re-read (from memory)
        .verified = true,
        .memory_budget_bytes = 16 * kGiB,  // of 24 GB VRAM
        .submission_budget_ms = 1000,      // Windows TDR 2 s (amdgpu's lockup_timeout is longer); half of it
        .work_gflops = 2000,               // about 61 TFLOP/s peak
        .work_gbytes_per_s = 400,          // 960 GB/s GDDR6
    },
    {
        .name = "intel-anv",
        .device = "Intel Iris Xe (Xe-LP, 96 EU, Tiger Lake), Mesa ANV",
        .note = "128-byte push constants, i915 preemption timeout",
        // ANV read in the stored src/intel/vulkan/anv_physical_device.c (openbsd/xenocara lib/mesa, a 2024-25
        // copy), an old (brw_context-era) anv_private.h, and a 2026 anv header with the limits #defines. Where they differ
        // the smaller number is kept.
        .api_version = VK_API_VERSION_1_3,         // anv_physical_device.c apiVersion = ANV_API_VERSION: 1.3 in older anv_api_version.h/anv_device.c, 1.4 in recent; 1.3 kept
        .max_storage_buffer_range = 1ull << 30,    // lower bound: anv_physical_device.c maxStorageBufferRange = MIN3(isl max_buffer_size, max heap size, UINT32_MAX)
        .max_texel_buffer_elements = 1ull << 27,   // anv_physical_device.c maxTexelBufferElements = 128 * 1024 * 1024
        .max_push_constants_size = 128,            // maxPushConstantsSize = MAX_PUSH_CONSTANTS_SIZE: 128 in the old anv_private.h, 256 in the 2026 header; 128 kept
        .max_shared_memory = 48 * 1024,            // 2026 anv header MAX_SLM_SIZE (48 * 1024), the stated cap across SKUs; anv_physical_device.c (2024-25) reported intel_device_info_get_max_slm_size() (Gfx12 value not read)
        .max_workgroup_invocations = 1024,         // anv_physical_device.c maxComputeWorkGroupInvocations = MIN2(1024, 32 * max_cs_workgroup_threads) (TGL thread count not read; 1024 if >= 32)
        .max_workgroup_count = {65535, 65535, 65535},  // anv_physical_device.c maxComputeWorkGroupCount = {65535, 65535, 65535}
        .max_workgroup_size = {1024, 1024, 1024},      // anv_physical_device.c maxComputeWorkGroupSize = max_workgroup_size each (as invocations)
        .max_per_stage_storage_buffers = 64,  // lower bound: anv_physical_device.c desc_limits.max_ssbos = descriptor heap size / descriptor size (heap sizes not read)
        .max_per_stage_sampled_images = 64,   // lower bound: desc_limits.max_images, computed as above
        .max_bound_descriptor_sets = 8,       // maxBoundDescriptorSets = MAX_SETS: 8 in the old anv_private.h, 32 in the 2026 header; 8 kept
        .subgroup_size = 32,                  // anv_physical_device.c subgroupSize = BRW_SUBGROUP_SIZE (brw_compiler.h: 32)
        .subgroup_ops = kMostOps,             // anv_physical_device.c subgroupSupportedOperations: all eight of kMostOps (+ rotate)
        .subgroup_stages = VK_SHADER_STAGE_ALL,  // anv_physical_device.c subgroupSupportedStages = every shader stage
        .storage_buffer_16bit = true,         // anv_physical_device.c KHR_16bit_storage = !instance->no_16bit
        .shader_float16 = true,               // anv_physical_device.c KHR_shader_float16_int8 = !instance->no_16bit
        .shader_int8 = true,                  // as shaderFloat16 (KHR_shader_float16_int8)
        .shader_int16 = true,                 // not re-read (from memory)
        .shader_int64 = true,                 // not re-read (from memory)
        .shader_float64 = false,              // not re-read: Xe-LP has no fp64 hardware (anv reports it with has_64bit_float or fp64 emulation; from memory)
        .timestamps = true,                   // not re-read (from memory)
        .verified = true,
        .memory_budget_bytes = 4 * kGiB,  // a quarter of a 16 GB laptop
        .submission_budget_ms = 300,      // linux i915 Kconfig.profile DRM_I915_PREEMPT_TIMEOUT 640 ms; about half
        .work_gflops = 150,               // about 2 TFLOP/s peak
        .work_gbytes_per_s = 25,
    },
    {
        .name = "vulkan-1.1-minimum",
        .device = "the limits every Vulkan 1.1 device must have (spec, Required Limits)",
        .note = "128 MiB storage range, 64 Ki texels, 4 storage buffers per stage, 128 invocations",
        .api_version = VK_API_VERSION_1_1,
        .max_storage_buffer_range = 1ull << 27,  // spec: maxStorageBufferRange >= 2^27
        .max_texel_buffer_elements = 65536,      // spec: maxTexelBufferElements >= 65536
        .max_push_constants_size = 128,          // spec: maxPushConstantsSize >= 128
        .max_shared_memory = 16384,              // spec: maxComputeSharedMemorySize >= 16384
        .max_workgroup_invocations = 128,        // spec: maxComputeWorkGroupInvocations >= 128
        .max_workgroup_count = {65535, 65535, 65535},  // spec: maxComputeWorkGroupCount >= 65535
        .max_workgroup_size = {128, 128, 64},          // spec: maxComputeWorkGroupSize >= (128, 128, 64)
        .max_per_stage_storage_buffers = 4,            // spec: maxPerStageDescriptorStorageBuffers >= 4
        .max_per_stage_sampled_images = 16,            // spec: maxPerStageDescriptorSampledImages >= 16
        .max_bound_descriptor_sets = 4,                // spec: maxBoundDescriptorSets >= 4
        .subgroup_size = 1,                            // spec: subgroupSize >= 1
        .subgroup_ops = kBasic,                        // spec: supportedOperations must include basic
        .subgroup_stages = VK_SHADER_STAGE_COMPUTE_BIT,  // spec: supportedStages must include compute
        .storage_buffer_16bit = false,                 // optional feature
        .shader_float16 = false,                       // optional feature
        .shader_int8 = false,                          // optional feature
        .shader_int16 = false,                         // optional feature
        .shader_int64 = false,                         // optional feature
        .shader_float64 = false,                       // optional feature
        .timestamps = false,                           // optional: timestampValidBits may be 0
        .verified = true,
        .memory_budget_bytes = 1 * kGiB,               // no spec minimum; the smallest board we aim at
        .submission_budget_ms = 250,                   // the strictest watchdog above
        .work_gflops = 3,                              // the slowest device above
        .work_gbytes_per_s = 2,
    },
};

template <class T>
T clamp_to(T real, T limit) {
  return std::min(real, limit);
}

}  // namespace

const std::vector<DeviceProfile>& device_profiles() { return kProfiles; }

const DeviceProfile& find_device_profile(const std::string& name) {
  for (const DeviceProfile& p : kProfiles)
    if (name == p.name) return p;
  std::string names;
  for (const DeviceProfile& p : kProfiles) names += std::string(names.empty() ? "" : ", ") + p.name;
  throw Error("VKPOSE_DEVICE_PROFILE=" + name + " is not a device profile; valid: " + names);
}

DeviceCaps apply_device_profile(const DeviceCaps& real, const DeviceProfile& p) {
  DeviceCaps c = real;
  c.profile = p.name;
  c.api_version = clamp_to(real.api_version, p.api_version);
  c.max_storage_buffer_range = clamp_to(real.max_storage_buffer_range, p.max_storage_buffer_range);
  c.max_texel_buffer_elements = clamp_to(real.max_texel_buffer_elements, p.max_texel_buffer_elements);
  c.max_push_constants_size = clamp_to(real.max_push_constants_size, p.max_push_constants_size);
  c.max_shared_memory = clamp_to(real.max_shared_memory, p.max_shared_memory);
  c.max_workgroup_invocations = clamp_to(real.max_workgroup_invocations, p.max_workgroup_invocations);
  for (int i = 0; i < 3; ++i) {
    c.max_workgroup_count[i] = clamp_to(real.max_workgroup_count[i], p.max_workgroup_count[i]);
    c.max_workgroup_size[i] = clamp_to(real.max_workgroup_size[i], p.max_workgroup_size[i]);
  }
  c.max_per_stage_storage_buffers = clamp_to(real.max_per_stage_storage_buffers, p.max_per_stage_storage_buffers);
  c.max_per_stage_sampled_images = clamp_to(real.max_per_stage_sampled_images, p.max_per_stage_sampled_images);
  c.max_bound_descriptor_sets = clamp_to(real.max_bound_descriptor_sets, p.max_bound_descriptor_sets);
  // Not in the table: the specification's minimum maxPerStageResources (128) is a lower bound for
  // every profiled device, and more than any SwinDePose kernel binds.
  c.max_per_stage_resources = clamp_to(real.max_per_stage_resources, 128u);
  c.subgroup_ops = real.subgroup_ops & p.subgroup_ops;
  c.subgroup_stages = real.subgroup_stages & p.subgroup_stages;
  c.storage_buffer_16bit = real.storage_buffer_16bit && p.storage_buffer_16bit;
  c.shader_float16 = real.shader_float16 && p.shader_float16;
  c.shader_int8 = real.shader_int8 && p.shader_int8;
  c.shader_int16 = real.shader_int16 && p.shader_int16;
  c.shader_int64 = real.shader_int64 && p.shader_int64;
  c.shader_float64 = real.shader_float64 && p.shader_float64;
  c.timestamps = real.timestamps && p.timestamps;
  // The engine enables these through the Vulkan 1.2 feature structure only.
  if (c.api_version < VK_API_VERSION_1_2) c.shader_float16 = c.shader_int8 = false;
  c.memory_budget_bytes = p.memory_budget_bytes;
  c.submission_budget_ms = p.submission_budget_ms;
  c.work_gflops = p.work_gflops;
  c.work_gbytes_per_s = p.work_gbytes_per_s;
  // The profile's own record: the kernel paths the emulated driver would take, not lavapipe's.
  c.preferences = kernel_preferences_for(c);
  return c;
}

}  // namespace vkpose
