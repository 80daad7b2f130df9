// Device memory: buffers sub-allocated from large blocks, host-visible staging, peak accounting.
#pragma once
#include <cstdint>
#include <list>
#include <map>
#include <mutex>
#include <utility>
#include <string>

#include <vulkan/vulkan.h>

namespace vkpose {

struct DeviceCaps;

enum class MemoryKind {
  Device,   // device-local; what kernels read and write
  Staging,  // host-visible + coherent; uploads and read-backs
};

// A byte range of a VkBuffer. Cheap to copy; does not own anything.
struct BufferRegion {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // host pointer to `offset` when the memory is host-visible

  BufferRegion sub(VkDeviceSize at, VkDeviceSize bytes) const;
  // The same range with its size rounded up to `multiple` bytes. Every allocation and every
  // planned tensor starts on Allocator::alignment(), so the rounded tail is still its own.
  BufferRegion padded(VkDeviceSize multiple) const {
    BufferRegion r = *this;
    r.size = (size + multiple - 1) / multiple * multiple;
    return r;
  }
  bool overlaps(const BufferRegion& o) const {
    return buffer == o.buffer && offset < o.offset + o.size && o.offset < offset + size;
  }
};

class Allocator;

// An owned sub-allocation; returns its range to the block on destruction.
class Buffer {
 public:
  Buffer() = default;
  Buffer(Buffer&& o) noexcept { *this = std::move(o); }
  Buffer& operator=(Buffer&& o) noexcept;
  ~Buffer();
  const BufferRegion& region() const { return region_; }
  VkDeviceSize size() const { return region_.size; }
  void* mapped() const { return region_.mapped; }
  // Mapped and host-coherent: host writes need no flush, and a later submission sees them.
  bool host_writable() const { return region_.mapped && host_coherent_; }
  explicit operator bool() const { return region_.buffer != VK_NULL_HANDLE; }

 private:
  friend class Allocator;
  Allocator* owner_ = nullptr;
  MemoryKind kind_ = MemoryKind::Device;
  size_t block_ = 0;
  VkDeviceSize reserved_ = 0;  // size of the range taken from the block (aligned)
  bool host_coherent_ = false;
  BufferRegion region_;
};

struct MemoryStats {
  VkDeviceSize in_use = 0, peak = 0;
  VkDeviceSize reserved_blocks = 0;  // blocks held now; an empty block is returned at once
};

class Allocator {
 public:
  // Buffers are aligned for every use `caps` allows (storage and texel-buffer offsets).
  Allocator(VkPhysicalDevice physical_device, VkDevice device, const DeviceCaps& caps);
  ~Allocator();
  Allocator(const Allocator&) = delete;
  Allocator& operator=(const Allocator&) = delete;

  // `what` names the buffer in errors (e.g. out of device memory).
  Buffer allocate(VkDeviceSize bytes, MemoryKind kind, const std::string& what);

  // Caps device-kind allocations, as if the device had only this much memory (0 = no cap).
  // Used to test out-of-memory handling and to emulate small devices.
  void set_device_budget(VkDeviceSize bytes) { device_budget_ = bytes; }
  VkDeviceSize device_budget() const { return device_budget_; }

  MemoryStats stats(MemoryKind kind) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_[int(kind)];
  }
  VkDeviceSize alignment() const { return alignment_; }
  // The bytes an allocation or a planned tensor of `bytes` reserves, and that a texel view of it
  // covers: a multiple of alignment() whose bits 8-15 are not all zero. Why: lavapipe (Mesa 22.3)
  // compiles one variant of a pipeline per kind of texel view it sees, and a view whose byte range
  // has bits 8-15 zero is another kind (its u.buf.size aliases the view's last_level); the
  // variants after a pipeline's first are keyed on NIR that the first compile rewrote, so their
  // disk-cache keys differ between processes and miss at every start. Blocks are never a power of
  // two in size for the same reason (pot_width is in the key too).
  VkDeviceSize reserved_bytes(VkDeviceSize bytes) const;

 private:
  friend class Buffer;
  struct Block {
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    uint8_t* mapped = nullptr;
    bool host_coherent = false;
    std::map<VkDeviceSize, VkDeviceSize> free;  // offset -> size, coalesced
  };
  void release(Buffer& b);
  size_t create_block(MemoryKind kind, VkDeviceSize bytes, const std::string& what);
  uint32_t memory_type(MemoryKind kind, uint32_t allowed_types, const std::string& what) const;

  VkPhysicalDevice physical_device_;
  VkDevice device_;
  mutable std::mutex mutex_;  // threads sharing a Context allocate concurrently
  VkDeviceSize alignment_ = 256;
  VkDeviceSize device_budget_ = 0;
  std::map<size_t, Block> blocks_[2];
  size_t next_block_id_ = 0;
  MemoryStats stats_[2];
};

}  // namespace vkpose
