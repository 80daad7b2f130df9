// Command recording and replay. A CommandList is recorded once and submitted every frame. The
// list inserts every barrier itself from the accesses each command declares, so op code never
// writes a barrier: a command that reads a range written since the last barrier, or writes a
// range read or written since then, gets one barrier in front of it.
//
// Work budget: when the device has one (DeviceCaps::submission_budget_ms), the list is recorded
// into segments, each estimated to run within the budget, submitted as separate batches; a
// dispatch estimated over the budget is split into chunks of whole workgroups along its outermost
// dimension (vkCmdDispatchBase, so shaders see the same workgroup ids). Each segment begins with
// a global barrier, which orders it after everything submitted before it.
//
// Timestamps: one before the first dispatch, then one at the end of every dispatch
// (BOTTOM_OF_PIPE: written once all earlier commands are done); a dispatch is charged the time
// since the previous one's end. With overlapping dispatches the per-dispatch times are
// completion increments and add up to the wall time, never more.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "engine/memory.h"
#include "engine/pipeline.h"
#include "engine/profiler.h"

namespace vkpose {

class Context;

enum class Access : uint8_t { Read, Write, ReadWrite };

struct Binding {
  BufferRegion region;
  Access access = Access::Read;
  BindingType type = BindingType::Storage;
  VkFormat texel_format = VK_FORMAT_R32G32B32A32_SFLOAT;  // UniformTexel only
};

// Bytes per texel of the texel-buffer formats vkpose binds (R32F, RGBA32F, R16F, RGBA16F, R32I,
// RGBA32I, R32UI, RGBA32UI); throws for any other.
uint32_t texel_bytes(VkFormat format);

struct DispatchInfo {
  std::string name;   // op kind, for errors and the profile
  std::string scope;  // model stage, for the profile
  double flops = 0;
};

class CommandList {
 public:
  CommandList(Context& context, std::string name, bool profile);
  ~CommandList();
  CommandList(const CommandList&) = delete;
  CommandList& operator=(const CommandList&) = delete;

  // Recording. Each call checks its arguments against the device limits (those of the active
  // device profile, if any) and throws an Error naming the op, the shader, the limit and both
  // numbers before anything is submitted.
  void dispatch(const Pipeline& pipeline, const std::vector<Binding>& bindings, const void* push,
                uint32_t push_bytes, std::array<uint32_t, 3> groups, const DispatchInfo& info);
  void copy(const BufferRegion& src, const BufferRegion& dst, const std::string& what);
  void fill_zero(const BufferRegion& dst, const std::string& what);
  void finish();  // ends recording; makes every write visible to the host

  // Replay: submit and wait for completion. Timeouts, device loss and out-of-memory throw
  // DeviceError (core/error.h) or its subclasses, naming this list. The default timeout is 600 s
  // (a CPU device compiles every shader during its first run) or VKPOSE_GPU_TIMEOUT_S. After a
  // timeout the work stays in flight: the next run() first waits for it (the same timeout), and
  // only then resubmits.
  void run(uint64_t timeout_ns = default_timeout_ns());
  static uint64_t default_timeout_ns();

  // Timestamps of the last run (empty when the device has none or profiling is off).
  Profile profile() const;
  size_t dispatch_count() const { return infos_.size(); }
  uint64_t barrier_count() const { return barriers_; }
  size_t submission_count() const { return segments_.size(); }  // batches per run
  size_t chunked_dispatch_count() const { return chunked_; }     // dispatches split for the budget

 private:
  struct Pending {
    BufferRegion region;
    VkPipelineStageFlags stage;
  };
  void track(const std::vector<std::pair<BufferRegion, Access>>& accesses, VkPipelineStageFlags stage);
  void barrier(VkPipelineStageFlags dst_stage, VkAccessFlags dst_access);
  VkDescriptorSet allocate_set(const Pipeline& p);
  void begin_segment();
  // Starts a new segment first when `ms` more would overrun the budget; true if it did.
  bool reserve(double ms);
  double estimate_ms(double flops, double bytes) const;
  // Group counts and bound ranges against the device's limits (the rest of what a kernel needs
  // is checked when its pipeline is requested).
  void check_limits(const std::vector<Binding>& bindings, const std::array<uint32_t, 3>& groups,
                    const std::string& where) const;

  Context& context_;
  std::string name_;
  bool profile_ = false;
  bool finished_ = false;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;        // the segment being recorded
  std::vector<VkCommandBuffer> segments_;
  double segment_ms_ = 0;                        // estimated time recorded into cmd_
  size_t chunked_ = 0;
  bool base_timestamp_written_ = false;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  uint32_t query_capacity_ = 0;
  std::vector<VkDescriptorPool> descriptor_pools_;
  uint32_t sets_left_in_pool_ = 0;
  std::vector<VkBufferView> views_;
  std::vector<Pending> pending_writes_, pending_reads_;
  std::vector<DispatchInfo> infos_;
  uint64_t barriers_ = 0;
  bool ran_ = false;
  bool in_flight_ = false;  // submitted and not yet seen complete (the destructor waits)
};

}  // namespace vkpose
