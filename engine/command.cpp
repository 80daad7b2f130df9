#include "engine/command.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/fault_injection.h"

namespace vkpose {
namespace {
constexpr uint32_t kSetsPerPool = 256;
constexpr uint32_t kMaxQueries = 1 << 15;
constexpr VkAccessFlags kAllDeviceAccess = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                                           VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
constexpr VkPipelineStageFlags kDeviceStages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;

}  // namespace

uint32_t texel_bytes(VkFormat f) {
  switch (f) {
    case VK_FORMAT_R32G32B32A32_SFLOAT: case VK_FORMAT_R32G32B32A32_UINT: case VK_FORMAT_R32G32B32A32_SINT: return 16;
    case VK_FORMAT_R32_SFLOAT: case VK_FORMAT_R32_UINT: case VK_FORMAT_R32_SINT: return 4;
    case VK_FORMAT_R16G16B16A16_SFLOAT: return 8;
    case VK_FORMAT_R16_SFLOAT: return 2;
    default: throw Error("texel buffer format " + std::to_string(int(f)) + " is not one vkpose binds");
  }
}

CommandList::CommandList(Context& context, std::string name, bool profile)
    : context_(context), name_(std::move(name)), profile_(profile && context.caps().timestamps) {
  VkDevice dev = context.device();
  VkCommandPoolCreateInfo pinfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pinfo.queueFamilyIndex = context.queue_family();
  vk_check(vkCreateCommandPool(dev, &pinfo, nullptr, &pool_), "vkCreateCommandPool for '" + name_ + "'");
  VkFenceCreateInfo finfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  vk_check(vkCreateFence(dev, &finfo, nullptr, &fence_), "vkCreateFence for '" + name_ + "'");
  if (profile_) {
    VkQueryPoolCreateInfo qinfo{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qinfo.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qinfo.queryCount = query_capacity_ = kMaxQueries;
    vk_check(vkCreateQueryPool(dev, &qinfo, nullptr, &queries_), "vkCreateQueryPool for '" + name_ + "'");
  }
  begin_segment();
}

void CommandList::begin_segment() {
  VkDevice dev = context_.device();
  const bool first = segments_.empty();
  if (!first) vk_check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer for '" + name_ + "'");
  VkCommandBufferAllocateInfo ainfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ainfo.commandPool = pool_;
  ainfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ainfo.commandBufferCount = 1;
  vk_check(vkAllocateCommandBuffers(dev, &ainfo, &cmd_), "vkAllocateCommandBuffers for '" + name_ + "'");
  segments_.push_back(cmd_);
  segment_ms_ = 0;
  VkCommandBufferBeginInfo binfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  vk_check(vkBeginCommandBuffer(cmd_, &binfo), "vkBeginCommandBuffer for '" + name_ + "'");
  if (first && profile_) vkCmdResetQueryPool(cmd_, queries_, 0, query_capacity_);
  // The first segment: the previous replay of this same list (or any earlier submission) may
  // still own the memory this one touches. Later segments: the previous segment's writes. Either
  // way a global barrier orders everything after all earlier submitted work.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, kDeviceStages, 0, 1, &mb, 0, nullptr, 0, nullptr);
  if (!first) ++barriers_;
  pending_writes_.clear();
  pending_reads_.clear();
}

double CommandList::estimate_ms(double flops, double bytes) const {
  const DeviceCaps& c = context_.caps();
  if (c.submission_budget_ms <= 0) return 0;
  // 1 GFLOP/s is 1e6 FLOP per ms, 1 GB/s 1e6 bytes per ms.
  return (c.work_gflops > 0 ? flops / (c.work_gflops * 1e6) : 0) +
         (c.work_gbytes_per_s > 0 ? bytes / (c.work_gbytes_per_s * 1e6) : 0);
}

bool CommandList::reserve(double ms) {
  const double budget = context_.caps().submission_budget_ms;
  bool split = false;
  if (budget > 0 && segment_ms_ > 0 && segment_ms_ + ms > budget) {
    begin_segment();
    split = true;
  }
  segment_ms_ += ms;
  return split;
}

CommandList::~CommandList() {
  VkDevice dev = context_.device();
  // After a timeout the GPU may still use this list's objects: wait before destroying them.
  if (in_flight_) vkWaitForFences(dev, 1, &fence_, VK_TRUE, UINT64_MAX);
  for (VkBufferView v : views_) vkDestroyBufferView(dev, v, nullptr);
  for (VkDescriptorPool p : descriptor_pools_) vkDestroyDescriptorPool(dev, p, nullptr);
  if (queries_) vkDestroyQueryPool(dev, queries_, nullptr);
  vkDestroyFence(dev, fence_, nullptr);
  vkDestroyCommandPool(dev, pool_, nullptr);
}

void CommandList::barrier(VkPipelineStageFlags dst_stage, VkAccessFlags dst_access) {
  VkPipelineStageFlags src_stage = 0;
  std::vector<VkBufferMemoryBarrier> barriers;
  for (const Pending& w : pending_writes_) {
    src_stage |= w.stage;
    VkBufferMemoryBarrier b{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    b.srcAccessMask = (w.stage & VK_PIPELINE_STAGE_TRANSFER_BIT) ? VK_ACCESS_TRANSFER_WRITE_BIT : VK_ACCESS_SHADER_WRITE_BIT;
    b.dstAccessMask = dst_access;
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.buffer = w.region.buffer;
    b.offset = w.region.offset;
    b.size = w.region.size;
    barriers.push_back(b);
  }
  for (const Pending& r : pending_reads_) src_stage |= r.stage;  // write-after-read: execution only
  if (!src_stage) return;
  vkCmdPipelineBarrier(cmd_, src_stage, dst_stage, 0, 0, nullptr, uint32_t(barriers.size()), barriers.data(), 0,
                       nullptr);
  ++barriers_;
  pending_writes_.clear();
  pending_reads_.clear();
}

void CommandList::track(const std::vector<std::pair<BufferRegion, Access>>& accesses, VkPipelineStageFlags stage) {
  bool hazard = false;
  for (const auto& [region, access] : accesses) {
    for (const Pending& w : pending_writes_) hazard |= w.region.overlaps(region);
    if (access != Access::Read)
      for (const Pending& r : pending_reads_) hazard |= r.region.overlaps(region);
  }
  // Later commands may be of either kind, so the barrier makes writes visible to both stages.
  if (hazard) barrier(kDeviceStages, kAllDeviceAccess);
  for (const auto& [region, access] : accesses) {
    if (access != Access::Write) pending_reads_.push_back({region, stage});
    if (access != Access::Read) pending_writes_.push_back({region, stage});
  }
}

VkDescriptorSet CommandList::allocate_set(const Pipeline& p) {
  VkDevice dev = context_.device();
  if (sets_left_in_pool_ == 0) {
    VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * 8},
                                    {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSetsPerPool * 8}};
    VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    info.maxSets = kSetsPerPool;
    info.poolSizeCount = 2;
    info.pPoolSizes = sizes;
    VkDescriptorPool pool;
    vk_check(vkCreateDescriptorPool(dev, &info, nullptr, &pool), "vkCreateDescriptorPool for '" + name_ + "'");
    descriptor_pools_.push_back(pool);
    sets_left_in_pool_ = kSetsPerPool;
  }
  if (p.desc.bindings.size() > 8) throw Error("pipeline '" + p.desc.shader + "' has more than 8 bindings");
  VkDescriptorSetAllocateInfo ainfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ainfo.descriptorPool = descriptor_pools_.back();
  ainfo.descriptorSetCount = 1;
  ainfo.pSetLayouts = &p.set_layout;
  VkDescriptorSet set;
  vk_check(vkAllocateDescriptorSets(dev, &ainfo, &set), "vkAllocateDescriptorSets for '" + name_ + "'");
  --sets_left_in_pool_;
  return set;
}

namespace {
std::string on_device(const DeviceCaps& c) {
  return c.profile.empty() ? " on this device" : " on device profile '" + c.profile + "'";
}
}  // namespace

// What a dispatch adds to its pipeline's needs (checked by the pipeline store when the pipeline is
// requested, engine/requirements.h): its group counts and the sizes of the ranges it binds.
void CommandList::check_limits(const std::vector<Binding>& bindings, const std::array<uint32_t, 3>& groups,
                               const std::string& where) const {
  const DeviceCaps& caps = context_.caps();
  auto over = [&](const std::string& what, uint64_t need, const std::string& limit, uint64_t have) {
    throw Error(where + ": " + what + " " + std::to_string(need) + " exceeds " + limit + " = " + std::to_string(have) +
                on_device(caps));
  };
  for (int i = 0; i < 3; ++i) {
    if (groups[i] == 0) throw Error(where + ": workgroup count 0 in dimension " + std::to_string(i));
    if (groups[i] > caps.max_workgroup_count[i])
      over("workgroup count", groups[i], "maxComputeWorkGroupCount[" + std::to_string(i) + "]", caps.max_workgroup_count[i]);
  }
  for (size_t i = 0; i < bindings.size(); ++i) {
    const Binding& b = bindings[i];
    const std::string binding = "binding " + std::to_string(i) + " of";
    if (b.type == BindingType::Storage) {
      if (b.region.size > caps.max_storage_buffer_range)
        over(binding, b.region.size, "maxStorageBufferRange", caps.max_storage_buffer_range);
    } else {
      const uint32_t tb = texel_bytes(b.texel_format);
      const uint64_t texels = (b.region.size + tb - 1) / tb;
      if (texels > caps.max_texel_buffer_elements)
        over(binding + " texels", texels, "maxTexelBufferElements", caps.max_texel_buffer_elements);
    }
  }
}

void CommandList::dispatch(const Pipeline& p, const std::vector<Binding>& bindings, const void* push,
                           uint32_t push_bytes, std::array<uint32_t, 3> groups, const DispatchInfo& info) {
  if (finished_) throw Error("command list '" + name_ + "' is finished; cannot record '" + info.name + "'");
  const std::string where = "op '" + info.name + "' (shader " + p.desc.shader + ")";
  if (bindings.size() != p.desc.bindings.size())
    throw Error(where + ": " + std::to_string(bindings.size()) + " buffers bound, pipeline expects " +
                std::to_string(p.desc.bindings.size()));
  if (push_bytes != p.desc.push_constant_bytes)
    throw Error(where + ": push constant size " + std::to_string(push_bytes) + " != " +
                std::to_string(p.desc.push_constant_bytes));
  for (size_t i = 0; i < bindings.size(); ++i) {
    if (!bindings[i].region.buffer || bindings[i].region.size == 0)
      throw Error(where + ": binding " + std::to_string(i) + " is empty");
    if (bindings[i].type != p.desc.bindings[i]) throw Error(where + ": binding " + std::to_string(i) + " has the wrong type");
  }
  check_limits(bindings, groups, where);

  VkDescriptorSet set = allocate_set(p);
  std::vector<VkWriteDescriptorSet> writes(bindings.size());
  std::vector<VkDescriptorBufferInfo> infos(bindings.size());
  std::vector<VkBufferView> views(bindings.size());
  std::vector<std::pair<BufferRegion, Access>> accesses;
  double bytes = 0;
  for (size_t i = 0; i < bindings.size(); ++i) {
    const Binding& b = bindings[i];
    BufferRegion view = b.region;
    VkWriteDescriptorSet& w = writes[i];
    w = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = uint32_t(i);
    w.descriptorCount = 1;
    if (b.type == BindingType::Storage) {
      infos[i] = {b.region.buffer, b.region.offset, b.region.size};
      w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      w.pBufferInfo = &infos[i];
    } else {
      // The view covers what the tensor reserved (Allocator::reserved_bytes: one lavapipe shader
      // variant per pipeline), within the device's texel limit that the tensor itself was checked
      // against; every texel binding starts where its allocation or tensor does.
      const VkDeviceSize tb = texel_bytes(b.texel_format);
      view.size = std::min<VkDeviceSize>(context_.allocator().reserved_bytes(b.region.size),
                                         VkDeviceSize(context_.caps().max_texel_buffer_elements) * tb);
      VkBufferViewCreateInfo vinfo{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
      vinfo.buffer = b.region.buffer;
      vinfo.format = b.texel_format;
      vinfo.offset = b.region.offset;
      vinfo.range = view.size;
      vk_check(vkCreateBufferView(context_.device(), &vinfo, nullptr, &views[i]), where + ": vkCreateBufferView");
      views_.push_back(views[i]);
      w.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
      w.pTexelBufferView = &views[i];
    }
    accesses.push_back({view, b.access});  // the whole view: its tail may be another tensor's past writes
    bytes += double(b.region.size);
  }
  vkUpdateDescriptorSets(context_.device(), uint32_t(writes.size()), writes.data(), 0, nullptr);

  const uint32_t q = uint32_t(infos_.size()) + 1;  // query 0 is the base timestamp
  if (profile_ && q + 1 > query_capacity_) throw Error("command list '" + name_ + "': too many dispatches to profile");
  // Chunks along the outermost dimension that has more than one workgroup: the shaders' linear
  // index (grid.glsl) uses gl_NumWorkGroups.x, which stays whole.
  const double ms = estimate_ms(info.flops, bytes);
  const double budget = context_.caps().submission_budget_ms;
  const int dim = groups[2] > 1 ? 2 : groups[1] > 1 ? 1 : 0;
  uint32_t chunks = budget > 0 && ms > budget ? uint32_t(std::min<double>(std::ceil(ms / budget), groups[dim])) : 1;
  const uint32_t per_chunk = (groups[dim] + chunks - 1) / chunks;
  chunks = (groups[dim] + per_chunk - 1) / per_chunk;
  if (chunks > 1) ++chunked_;
  for (uint32_t c = 0; c < chunks; ++c) {
    std::array<uint32_t, 3> base = {0, 0, 0}, count = groups;
    base[dim] = c * per_chunk;
    count[dim] = std::min(per_chunk, groups[dim] - base[dim]);
    const bool new_segment = reserve(ms * count[dim] / groups[dim]);
    if (c == 0 || new_segment) {
      track(accesses, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
      if (profile_ && !base_timestamp_written_) {
        vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 0);
        base_timestamp_written_ = true;
      }
      vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
      vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, 1, &set, 0, nullptr);
      if (push_bytes) vkCmdPushConstants(cmd_, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
    }
    if (base[dim] == 0) vkCmdDispatch(cmd_, count[0], count[1], count[2]);
    else vkCmdDispatchBase(cmd_, base[0], base[1], base[2], count[0], count[1], count[2]);
  }
  if (profile_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, q);
  infos_.push_back(info);
}

void CommandList::copy(const BufferRegion& src, const BufferRegion& dst, const std::string& what) {
  if (finished_) throw Error("command list '" + name_ + "' is finished; cannot record copy '" + what + "'");
  if (src.size != dst.size)
    throw Error("copy '" + what + "': source is " + std::to_string(src.size) + " bytes, destination " +
                std::to_string(dst.size));
  reserve(estimate_ms(0, 2.0 * double(src.size)));
  track({{src, Access::Read}, {dst, Access::Write}}, VK_PIPELINE_STAGE_TRANSFER_BIT);
  VkBufferCopy region{src.offset, dst.offset, src.size};
  vkCmdCopyBuffer(cmd_, src.buffer, dst.buffer, 1, &region);
}

void CommandList::fill_zero(const BufferRegion& dst, const std::string& what) {
  if (finished_) throw Error("command list '" + name_ + "' is finished; cannot record fill '" + what + "'");
  if (dst.size % 4 || dst.offset % 4) throw Error("fill '" + what + "': range not 4-byte aligned");
  reserve(estimate_ms(0, double(dst.size)));
  track({{dst, Access::Write}}, VK_PIPELINE_STAGE_TRANSFER_BIT);
  vkCmdFillBuffer(cmd_, dst.buffer, dst.offset, dst.size, 0);
}

void CommandList::finish() {
  if (finished_) return;
  // Make every device write visible to the host (read-backs follow the fence wait): a global
  // barrier, since writes made visible to later device commands are not yet visible to the host.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, kDeviceStages, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  ++barriers_;
  pending_writes_.clear();
  pending_reads_.clear();
  vk_check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer for '" + name_ + "'");
  finished_ = true;
}

void CommandList::run(uint64_t timeout_ns) {
  if (!finished_) finish();
  VkDevice dev = context_.device();
  const std::string what = "'" + name_ + "' (" + std::to_string(infos_.size()) + " dispatches" +
                           (infos_.empty() ? std::string() : ", first '" + infos_.front().name + "', last '" + infos_.back().name + "'") + ")";
  const std::string limit = std::to_string(timeout_ns / 1000000) + " ms (VKPOSE_GPU_TIMEOUT_S raises the limit)";
  if (in_flight_) {
    // An earlier run timed out and its submission may still execute: its fence may not be reset
    // nor its command buffers resubmitted until it has finished.
    VkResult r = vkWaitForFences(dev, 1, &fence_, VK_TRUE, timeout_ns);
    if (r == VK_TIMEOUT) throw_vk_error(r, "GPU work " + what + " of an earlier run still did not finish within " + limit);
    vk_check(r, "waiting for the earlier run of " + what);
    in_flight_ = false;
  }
  vk_check(vkResetFences(dev, 1, &fence_), "vkResetFences");
  const auto t0 = Clock::now();
  std::vector<VkSubmitInfo> batches(segments_.size(), {VK_STRUCTURE_TYPE_SUBMIT_INFO});
  for (size_t i = 0; i < segments_.size(); ++i) {
    batches[i].commandBufferCount = 1;
    batches[i].pCommandBuffers = &segments_[i];
  }
  vk_check(context_.submit(batches, fence_), "vkQueueSubmit of " + what);
  in_flight_ = true;
  VkResult r = injected_fault(FaultPoint::Wait);
  if (r == VK_SUCCESS) r = vkWaitForFences(dev, 1, &fence_, VK_TRUE, timeout_ns);
  if (r == VK_TIMEOUT) throw_vk_error(r, "GPU work " + what + " did not finish within " + limit);
  if (r != VK_ERROR_DEVICE_LOST) in_flight_ = false;
  vk_check(r, "running " + what);
  ran_ = true;
  if (context_.trace().enabled()) context_.trace().add_run(name_, ms_since(t0));
}

uint64_t CommandList::default_timeout_ns() {
  if (const char* env = std::getenv("VKPOSE_GPU_TIMEOUT_S")) {
    char* end = nullptr;
    const double s = std::strtod(env, &end);
    if (end && *end == '\0' && s > 0) return uint64_t(s * 1e9);
    throw Error(std::string("VKPOSE_GPU_TIMEOUT_S='") + env + "' is not a positive number of seconds");
  }
  return 600'000'000'000ull;
}

Profile CommandList::profile() const {
  Profile prof;
  if (!profile_ || !ran_ || infos_.empty()) return prof;
  std::vector<uint64_t> ticks(infos_.size() + 1);
  vk_check(vkGetQueryPoolResults(context_.device(), queries_, 0, uint32_t(ticks.size()), ticks.size() * 8, ticks.data(),
                                 8, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
           "vkGetQueryPoolResults for '" + name_ + "'");
  const uint64_t mask = context_.caps().timestamp_valid_bits >= 64 ? ~0ull : ((1ull << context_.caps().timestamp_valid_bits) - 1);
  const double period_ms = context_.caps().timestamp_period_ns * 1e-6;
  for (size_t i = 0; i < infos_.size(); ++i) {
    const uint64_t t0 = ticks[i] & mask, t1 = ticks[i + 1] & mask;
    prof.dispatches.push_back({infos_[i].name, infos_[i].scope, infos_[i].flops, double((t1 - t0) & mask) * period_ms});
  }
  return prof;
}

}  // namespace vkpose
