#include "engine/memory.h"

#include <algorithm>
#include <cstdlib>

#include "engine/device_caps.h"
#include "engine/error.h"
#include "engine/fault_injection.h"

namespace vkpose {
namespace {
constexpr VkDeviceSize kMiB = 1 << 20;
constexpr VkDeviceSize kMinBlock[2] = {64 * kMiB, 16 * kMiB};
constexpr const char* kKindName[2] = {"device", "staging"};

VkDeviceSize align_up(VkDeviceSize v, VkDeviceSize a) { return (v + a - 1) / a * a; }
}  // namespace

BufferRegion BufferRegion::sub(VkDeviceSize at, VkDeviceSize bytes) const {
  if (at + bytes > size) throw Error("buffer sub-range out of bounds");
  BufferRegion r = *this;
  r.offset += at;
  r.size = bytes;
  r.mapped = mapped ? static_cast<uint8_t*>(mapped) + at : nullptr;
  return r;
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    if (owner_) owner_->release(*this);
    owner_ = std::exchange(o.owner_, nullptr);
    kind_ = o.kind_;
    block_ = o.block_;
    reserved_ = o.reserved_;
    host_coherent_ = o.host_coherent_;
    region_ = std::exchange(o.region_, {});
  }
  return *this;
}

Buffer::~Buffer() {
  if (owner_) owner_->release(*this);
}

Allocator::Allocator(VkPhysicalDevice physical_device, VkDevice device, const DeviceCaps& c)
    : physical_device_(physical_device), device_(device) {
  alignment_ = std::max<VkDeviceSize>({256, c.min_storage_buffer_offset_alignment, c.min_texel_buffer_offset_alignment});
}

Allocator::~Allocator() {
  VkDevice dev = device_;
  for (auto& kind : blocks_)
    for (auto& [id, b] : kind) {
      vkDestroyBuffer(dev, b.buffer, nullptr);
      vkFreeMemory(dev, b.memory, nullptr);
    }
}

uint32_t Allocator::memory_type(MemoryKind kind, uint32_t allowed_types, const std::string& what) const {
  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(physical_device_, &mem);
  auto find = [&](VkMemoryPropertyFlags want) -> int {
    for (uint32_t i = 0; i < mem.memoryTypeCount; ++i)
      if (((allowed_types >> i) & 1) && (mem.memoryTypes[i].propertyFlags & want) == want) return int(i);
    return -1;
  };
  int t = -1;
  if (kind == MemoryKind::Device) {
    t = find(VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  } else {
    t = find(VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    if (t < 0) t = find(VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
  }
  if (t < 0 && kind == MemoryKind::Device) t = find(0);  // any memory the buffer may use
  if (t < 0)
    throw Error("no " + std::string(kind == MemoryKind::Device ? "usable" : "host-visible, coherent") +
                " memory type for '" + what + "' on this device");
  return uint32_t(t);
}

size_t Allocator::create_block(MemoryKind kind, VkDeviceSize bytes, const std::string& what) {
  VkDevice dev = device_;
  Block b;
  b.size = std::max(kMinBlock[int(kind)], align_up(bytes, kMiB)) + alignment_;  // never a power of two
  VkBufferCreateInfo binfo{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  binfo.size = b.size;
  binfo.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  binfo.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  vk_check(vkCreateBuffer(dev, &binfo, nullptr, &b.buffer), "vkCreateBuffer for '" + what + "'");
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(dev, b.buffer, &req);
  VkMemoryAllocateInfo ainfo{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ainfo.allocationSize = req.size;
  ainfo.memoryTypeIndex = memory_type(kind, req.memoryTypeBits, what);
  VkResult r = injected_fault(FaultPoint::Allocate);
  if (r == VK_SUCCESS) r = vkAllocateMemory(dev, &ainfo, nullptr, &b.memory);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(dev, b.buffer, nullptr);
    vk_check(r, "out of " + std::string(kKindName[int(kind)]) + " memory allocating " +
                    std::to_string(b.size >> 20) + " MiB for '" + what + "' (" +
                    std::to_string(stats_[int(kind)].reserved_blocks >> 20) + " MiB already held)");
  }
  vk_check(vkBindBufferMemory(dev, b.buffer, b.memory, 0), "vkBindBufferMemory for '" + what + "'");
  VkMemoryPropertyFlags flags;
  {
    VkPhysicalDeviceMemoryProperties mem;
    vkGetPhysicalDeviceMemoryProperties(physical_device_, &mem);
    flags = mem.memoryTypes[ainfo.memoryTypeIndex].propertyFlags;
  }
  if (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
    void* p = nullptr;
    vk_check(vkMapMemory(dev, b.memory, 0, VK_WHOLE_SIZE, 0, &p), "vkMapMemory for '" + what + "'");
    b.mapped = static_cast<uint8_t*>(p);
    b.host_coherent = flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  }
  b.free[0] = b.size;
  stats_[int(kind)].reserved_blocks += b.size;
  size_t id = next_block_id_++;
  blocks_[int(kind)].emplace(id, std::move(b));
  return id;
}

VkDeviceSize Allocator::reserved_bytes(VkDeviceSize bytes) const {
  const VkDeviceSize r = align_up(bytes, alignment_);
  return ((r >> 8) & 0xFF) == 0 ? r + alignment_ : r;
}

Buffer Allocator::allocate(VkDeviceSize bytes, MemoryKind kind, const std::string& what) {
  if (bytes == 0) throw Error("zero-byte buffer requested for '" + what + "'");
  const VkDeviceSize need = reserved_bytes(bytes);
  std::lock_guard<std::mutex> lock(mutex_);
  MemoryStats& st = stats_[int(kind)];
  if (kind == MemoryKind::Device && device_budget_ && st.in_use + need > device_budget_)
    throw_vk_error(VK_ERROR_OUT_OF_DEVICE_MEMORY,
                   "out of device memory allocating " + std::to_string(bytes) + " bytes for '" + what +
                       "' (" + std::to_string(st.in_use) + " of " + std::to_string(device_budget_) +
                       " bytes in use)");
  auto& blocks = blocks_[int(kind)];
  auto take = [&](size_t id, Block& b) -> Buffer {
    for (auto it = b.free.begin(); it != b.free.end(); ++it) {
      if (it->second < need) continue;
      VkDeviceSize off = it->first, len = it->second;
      b.free.erase(it);
      if (len > need) b.free[off + need] = len - need;
      Buffer out;
      out.owner_ = this;
      out.kind_ = kind;
      out.block_ = id;
      out.reserved_ = need;
      out.host_coherent_ = b.host_coherent;
      out.region_ = {b.buffer, off, bytes, b.mapped ? b.mapped + off : nullptr};
      st.in_use += need;
      st.peak = std::max(st.peak, st.in_use);
      return out;
    }
    return {};
  };
  for (auto& [id, b] : blocks)
    if (Buffer out = take(id, b)) return out;
  size_t id = create_block(kind, need, what);
  return take(id, blocks.at(id));
}

void Allocator::release(Buffer& buf) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& blocks = blocks_[int(buf.kind_)];
  auto found = blocks.find(buf.block_);
  if (found == blocks.end()) return;
  auto& free = found->second.free;
  VkDeviceSize off = buf.region_.offset, len = buf.reserved_;
  auto next = free.lower_bound(off);
  if (next != free.end() && off + len == next->first) {  // merge with the following free range
    len += next->second;
    next = free.erase(next);
  }
  if (next != free.begin()) {  // merge with the preceding free range
    auto prev = std::prev(next);
    if (prev->first + prev->second == off) {
      prev->second += len;
      len = 0;
    }
  }
  if (len) free[off] = len;
  stats_[int(buf.kind_)].in_use -= buf.reserved_;
  buf.owner_ = nullptr;
  buf.region_ = {};
  // An empty block goes back to the driver (the weight upload's staging, a freed program), so
  // that memory held is memory in use.
  Block& b = found->second;
  if (free.size() == 1 && free.begin()->first == 0 && free.begin()->second == b.size) {
    vkDestroyBuffer(device_, b.buffer, nullptr);
    vkFreeMemory(device_, b.memory, nullptr);
    stats_[int(buf.kind_)].reserved_blocks -= b.size;
    blocks.erase(found);
  }
}

}  // namespace vkpose
