#include "engine/requirements.h"

#include <vulkan/vulkan.h>

#include "engine/device_caps.h"
#include "core/error.h"
#include "engine/pipeline_desc.h"
#include "engine/shader_registry.h"
#include "engine/spirv_layout.h"

namespace vkpose {
namespace {

// SPIR-V Capability enumerants (SPIR-V specification, section 3.31) and what each needs.
enum class Need { Always, SubgroupOp, Int16, Int64, Float16, Float64, Int8, Storage16 };
struct CapabilityInfo {
  uint32_t id;
  const char* name;
  Need need;
  VkSubgroupFeatureFlags subgroup_op = 0;
};
constexpr CapabilityInfo kCapabilities[] = {
    {0, "Matrix", Need::Always},
    {1, "Shader", Need::Always},
    {46, "SampledBuffer", Need::Always},  // uniform texel buffers: core Vulkan
    {47, "ImageBuffer", Need::Always},
    {50, "ImageQuery", Need::Always},
    {9, "Float16", Need::Float16},
    {10, "Float64", Need::Float64},
    {11, "Int64", Need::Int64},
    {22, "Int16", Need::Int16},
    {39, "Int8", Need::Int8},
    {4433, "StorageBuffer16BitAccess", Need::Storage16},
    {61, "GroupNonUniform", Need::SubgroupOp, VK_SUBGROUP_FEATURE_BASIC_BIT},
    {62, "GroupNonUniformVote", Need::SubgroupOp, VK_SUBGROUP_FEATURE_VOTE_BIT},
    {63, "GroupNonUniformArithmetic", Need::SubgroupOp, VK_SUBGROUP_FEATURE_ARITHMETIC_BIT},
    {64, "GroupNonUniformBallot", Need::SubgroupOp, VK_SUBGROUP_FEATURE_BALLOT_BIT},
    {65, "GroupNonUniformShuffle", Need::SubgroupOp, VK_SUBGROUP_FEATURE_SHUFFLE_BIT},
    {66, "GroupNonUniformShuffleRelative", Need::SubgroupOp, VK_SUBGROUP_FEATURE_SHUFFLE_RELATIVE_BIT},
    {67, "GroupNonUniformClustered", Need::SubgroupOp, VK_SUBGROUP_FEATURE_CLUSTERED_BIT},
    {68, "GroupNonUniformQuad", Need::SubgroupOp, VK_SUBGROUP_FEATURE_QUAD_BIT},
};

const CapabilityInfo* find_capability(uint32_t id) {
  for (const CapabilityInfo& c : kCapabilities)
    if (c.id == id) return &c;
  return nullptr;
}

std::string subgroup_op_names(VkSubgroupFeatureFlags ops) {
  std::string s;
  const std::pair<VkSubgroupFeatureFlagBits, const char*> names[] = {
      {VK_SUBGROUP_FEATURE_BASIC_BIT, "basic"},       {VK_SUBGROUP_FEATURE_VOTE_BIT, "vote"},
      {VK_SUBGROUP_FEATURE_ARITHMETIC_BIT, "arithmetic"}, {VK_SUBGROUP_FEATURE_BALLOT_BIT, "ballot"},
      {VK_SUBGROUP_FEATURE_SHUFFLE_BIT, "shuffle"},   {VK_SUBGROUP_FEATURE_SHUFFLE_RELATIVE_BIT, "shuffle relative"},
      {VK_SUBGROUP_FEATURE_CLUSTERED_BIT, "clustered"}, {VK_SUBGROUP_FEATURE_QUAD_BIT, "quad"}};
  for (const auto& [bit, name] : names)
    if (ops & bit) s += (s.empty() ? "" : ", ") + std::string(name);
  return s.empty() ? "none" : s;
}

std::string version_string(uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v));
}

// "needs <amount> <what>; the device's <limit> is <has>"
std::string over(uint64_t amount, const std::string& what, const std::string& limit, uint64_t has) {
  return "needs " + std::to_string(amount) + " " + what + "; the device's " + limit + " is " + std::to_string(has);
}

}  // namespace

std::string spirv_capability_name(uint32_t capability) {
  const CapabilityInfo* c = find_capability(capability);
  return c ? c->name : "capability " + std::to_string(capability);
}

KernelNeeds kernel_needs(const PipelineDesc& desc, const ShaderModuleData& module) {
  KernelNeeds n;
  n.kernel = module.name;
  n.spirv_version = module.spirv_version();
  n.capabilities.assign(module.capabilities, module.capabilities + module.capability_count);
  n.workgroup_size = desc.spec.empty() ? 0 : uint32_t(desc.spec[0]);
  n.shared_bytes = workgroup_memory_bytes(module, desc.spec);
  for (BindingType t : desc.bindings) ++(t == BindingType::Storage ? n.storage_buffers : n.texel_buffers);
  n.push_constant_bytes = desc.push_constant_bytes;
  return n;
}

std::string missing_need(const DeviceCaps& caps, const KernelNeeds& n) {
  // SPIR-V 1.3 modules (--target-env vulkan1.1) need Vulkan 1.1; a 1.0 device is refused here.
  if (n.spirv_version > 0x00010000 && caps.api_version < VK_API_VERSION_1_1)
    return "needs Vulkan 1.1 (SPIR-V " + std::to_string((n.spirv_version >> 16) & 0xFF) + "." +
           std::to_string((n.spirv_version >> 8) & 0xFF) + "); the device reports Vulkan " +
           version_string(caps.api_version);
  VkSubgroupFeatureFlags subgroup = 0;
  for (uint32_t id : n.capabilities) {
    const CapabilityInfo* c = find_capability(id);
    if (!c) return "needs SPIR-V capability " + std::to_string(id) + ", which vkpose does not know how to check";
    const auto feature = [&](bool has, const char* what) {
      return has ? std::string() : std::string("needs ") + what + " (SPIR-V " + c->name + "); the device reports none";
    };
    std::string m;
    switch (c->need) {
      case Need::Always: break;
      case Need::SubgroupOp: subgroup |= c->subgroup_op; break;
      case Need::Int16: m = feature(caps.shader_int16, "16-bit integers"); break;
      case Need::Int64: m = feature(caps.shader_int64, "64-bit integers"); break;
      case Need::Float16: m = feature(caps.shader_float16, "16-bit float arithmetic"); break;
      case Need::Float64: m = feature(caps.shader_float64, "64-bit floats"); break;
      case Need::Int8: m = feature(caps.shader_int8, "8-bit integers"); break;
      case Need::Storage16: m = feature(caps.storage_buffer_16bit, "16-bit storage buffer access"); break;
    }
    if (!m.empty()) return m;
  }
  if (subgroup) {
    const VkSubgroupFeatureFlags has =
        (caps.subgroup_stages & VK_SHADER_STAGE_COMPUTE_BIT) ? caps.subgroup_ops : VkSubgroupFeatureFlags(0);
    const VkSubgroupFeatureFlags lacking = subgroup & ~has;
    if (lacking)
      return "needs subgroup " + subgroup_op_names(lacking) + " operations in compute shaders; the device reports " +
             subgroup_op_names(has);
  }
  if (n.workgroup_size > caps.max_workgroup_size[0])
    return over(n.workgroup_size, "invocations per workgroup", "maxComputeWorkGroupSize[0]", caps.max_workgroup_size[0]);
  if (n.workgroup_size > caps.max_workgroup_invocations)
    return over(n.workgroup_size, "invocations per workgroup", "maxComputeWorkGroupInvocations", caps.max_workgroup_invocations);
  if (n.shared_bytes > caps.max_shared_memory)
    return over(n.shared_bytes, "bytes of shared memory", "maxComputeSharedMemorySize", caps.max_shared_memory);
  if (n.storage_buffers > caps.max_per_stage_storage_buffers)
    return over(n.storage_buffers, "storage buffers", "maxPerStageDescriptorStorageBuffers",
                caps.max_per_stage_storage_buffers);
  if (n.texel_buffers > caps.max_per_stage_sampled_images)
    return over(n.texel_buffers, "uniform texel buffers", "maxPerStageDescriptorSampledImages",
                caps.max_per_stage_sampled_images);
  if (n.storage_buffers + n.texel_buffers > caps.max_per_stage_resources)
    return over(n.storage_buffers + n.texel_buffers, "descriptors", "maxPerStageResources", caps.max_per_stage_resources);
  if (caps.max_bound_descriptor_sets < 1)  // every kernel binds one set
    return over(1, "descriptor set", "maxBoundDescriptorSets", caps.max_bound_descriptor_sets);
  if (n.push_constant_bytes > caps.max_push_constants_size)
    return over(n.push_constant_bytes, "bytes of push constants", "maxPushConstantsSize", caps.max_push_constants_size);
  return "";
}

void check_kernel_needs(const DeviceCaps& caps, const KernelNeeds& needs) {
  const std::string missing = missing_need(caps, needs);
  if (missing.empty()) return;
  const std::string device = caps.profile.empty()
                                 ? "device '" + caps.name + "'"
                                 : "device profile '" + caps.profile + "' (emulated on '" + caps.name + "')";
  throw Error(device + " cannot run kernel '" + needs.kernel + "': " + missing);
}

}  // namespace vkpose
