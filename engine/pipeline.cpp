#include "engine/pipeline.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <unistd.h>

#include "engine/cache_folder.h"
#include "engine/device_caps.h"
#include "engine/error.h"
#include "engine/shader_registry.h"
#include "engine/startup_trace.h"
#include "engine/vector_width.h"

namespace vkpose {
namespace {

// Our prefix in front of the driver's cache blob: it rejects files written by another device or
// driver version and truncated or corrupted files before the driver ever sees them.
struct CacheFileHeader {
  char magic[4] = {'V', 'K', 'P', 'C'};
  uint32_t vendor_id = 0, device_id = 0, driver_version = 0;
  uint8_t uuid[VK_UUID_SIZE] = {};
  uint64_t data_bytes = 0;
  uint64_t checksum = 0;  // FNV-1a over the data
};

uint64_t fnv1a(const uint8_t* p, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

CacheFileHeader header_for(const DeviceCaps& c) {
  CacheFileHeader h;
  h.vendor_id = c.vendor_id;
  h.device_id = c.device_id;
  h.driver_version = c.driver_version;
  std::memcpy(h.uuid, c.pipeline_cache_uuid, VK_UUID_SIZE);
  return h;
}

std::string default_cache_path(const DeviceCaps& c) {
  const char* off = std::getenv("VKPOSE_NO_PIPELINE_CACHE");
  if (off && std::string(off) != "0") return "";
  const std::string dir = vkpose_cache_folder();
  if (dir.empty()) return "";
  // lavapipe's pipelines are compiled for one vector width: a file per width, as Mesa's own cache
  // (engine/vector_width.h).
  char name[64];
  if (const int bits = lavapipe_vector_width(c.name))
    std::snprintf(name, sizeof name, "pipelines-%04x-%04x-%d-bits.bin", c.vendor_id, c.device_id, bits);
  else
    std::snprintf(name, sizeof name, "pipelines-%04x-%04x.bin", c.vendor_id, c.device_id);
  return dir + "/" + name;
}

}  // namespace

PipelineStore::PipelineStore(VkDevice device, const DeviceCaps& caps, StartupTrace& trace)
    : device_(device), caps_(caps), trace_(trace) {
  cache_path_ = default_cache_path(caps_);
  std::vector<uint8_t> initial = load_cache_file();
  cache_loaded_ = !initial.empty();
  if (trace_.enabled() && !cache_path_.empty())
    trace_.add_note("pipeline cache " + cache_path_ + ": " +
                    (cache_loaded_ ? "loaded, " + std::to_string(initial.size()) + " bytes" : "none usable"));
  VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  info.initialDataSize = initial.size();
  info.pInitialData = initial.empty() ? nullptr : initial.data();
  vk_check(vkCreatePipelineCache(device_, &info, nullptr, &cache_), "vkCreatePipelineCache");
}

PipelineStore::~PipelineStore() {
  if (created_any_) {
    try {
      save_cache_file();
    } catch (...) {
      // A cache that cannot be written only costs start-up time next run.
    }
  }
  for (auto& [desc, p] : pipelines_) destroy(*p);
  vkDestroyPipelineCache(device_, cache_, nullptr);
}

std::vector<uint8_t> PipelineStore::load_cache_file() const {
  if (cache_path_.empty()) return {};
  std::ifstream f(cache_path_, std::ios::binary);
  if (!f) return {};
  CacheFileHeader want = header_for(caps_), got;
  if (!f.read(reinterpret_cast<char*>(&got), sizeof got)) return {};
  if (std::memcmp(got.magic, want.magic, 4) || got.vendor_id != want.vendor_id || got.device_id != want.device_id ||
      got.driver_version != want.driver_version || std::memcmp(got.uuid, want.uuid, VK_UUID_SIZE) ||
      got.data_bytes > (256u << 20))
    return {};
  std::vector<uint8_t> data(got.data_bytes);
  if (!f.read(reinterpret_cast<char*>(data.data()), std::streamsize(data.size()))) return {};
  if (fnv1a(data.data(), data.size()) != got.checksum) return {};
  return data;
}

void PipelineStore::save_cache_file() const {
  if (cache_path_.empty()) return;
  size_t n = 0;
  vk_check(vkGetPipelineCacheData(device_, cache_, &n, nullptr), "vkGetPipelineCacheData");
  std::vector<uint8_t> data(n);
  vk_check(vkGetPipelineCacheData(device_, cache_, &n, data.data()), "vkGetPipelineCacheData");
  data.resize(n);
  CacheFileHeader h = header_for(caps_);
  h.data_bytes = data.size();
  h.checksum = fnv1a(data.data(), data.size());
  std::filesystem::create_directories(std::filesystem::path(cache_path_).parent_path());
  // Write then rename, so concurrent processes never read a half-written file.
  std::string tmp = cache_path_ + ".tmp" + std::to_string(::getpid());
  std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(&h), sizeof h);
  f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
  f.close();
  if (!f) {
    std::filesystem::remove(tmp);
    return;
  }
  std::filesystem::rename(tmp, cache_path_);
}

const Pipeline& PipelineStore::get(const PipelineDesc& desc) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = pipelines_.find(desc); it != pipelines_.end()) {
    check_kernel_needs(caps_, it->second->needs);
    return *it->second;
  }
  std::unique_ptr<Pipeline> p = create(desc);
  created_any_ = true;
  ++created_on_request_;
  return *pipelines_.emplace(desc, std::move(p)).first->second;
}

size_t PipelineStore::prepare(const std::vector<PipelineDesc>& descs) {
  std::vector<const PipelineDesc*> missing;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::set<PipelineDesc> seen;
    for (const PipelineDesc& d : descs)
      if (!pipelines_.count(d) && seen.insert(d).second) missing.push_back(&d);
  }
  if (missing.empty()) return 0;
  const auto t0 = Clock::now();
  // vkCreateComputePipelines may run on several threads at once, with one pipeline cache: the
  // cache is internally synchronized (it is not created EXTERNALLY_SYNCHRONIZED).
  std::vector<std::unique_ptr<Pipeline>> made(missing.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next.fetch_add(1)) < missing.size();) {
      try {
        made[i] = create(*missing[i]);
      } catch (...) {
        // Left to get(), which throws the same error where the serial order reaches it.
      }
    }
  };
  const size_t threads = std::min<size_t>(missing.size(), std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  size_t created = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  for (size_t i = 0; i < missing.size(); ++i)
    if (made[i] && pipelines_.try_emplace(*missing[i], std::move(made[i])).second) ++created;
  for (auto& p : made)  // what get() made meanwhile wins over its duplicate here
    if (p) destroy(*p);
  created_any_ |= created > 0;
  if (trace_.enabled()) trace_.add_pipeline_batch(created, ms_since(t0));
  return created;
}

std::unique_ptr<Pipeline> PipelineStore::create(const PipelineDesc& desc) const {
  if (desc.spec.empty() || desc.spec[0] <= 0)
    throw Error("pipeline '" + desc.shader + "': specialization constant 0 (workgroup size) not set");
  if (desc.push_constant_bytes > 128)
    throw Error("pipeline '" + desc.shader + "': push constants exceed the 128 bytes every device has");
  const ShaderModuleData& spirv = find_shader(desc.shader);
  const auto t0 = Clock::now();
  auto p = std::make_unique<Pipeline>();
  p->desc = desc;
  p->needs = kernel_needs(desc, spirv);
  check_kernel_needs(caps_, p->needs);
  try {
    create_objects(*p, spirv);
  } catch (...) {
    destroy(*p);  // whatever was made before the step that failed
    throw;
  }
  if (trace_.enabled()) trace_.add_pipeline(desc, ms_since(t0));
  return p;
}

void PipelineStore::create_objects(Pipeline& p, const ShaderModuleData& spirv) const {
  const PipelineDesc& desc = p.desc;
  VkDevice dev = device_;
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (uint32_t i = 0; i < desc.bindings.size(); ++i) {
    VkDescriptorSetLayoutBinding b{};
    b.binding = i;
    b.descriptorCount = 1;
    b.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    b.descriptorType = desc.bindings[i] == BindingType::Storage ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
                                                                : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    bindings.push_back(b);
  }
  VkDescriptorSetLayoutCreateInfo sinfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  sinfo.bindingCount = uint32_t(bindings.size());
  sinfo.pBindings = bindings.data();
  vk_check(vkCreateDescriptorSetLayout(dev, &sinfo, nullptr, &p.set_layout), "descriptor set layout for " + desc.shader);

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, desc.push_constant_bytes};
  VkPipelineLayoutCreateInfo linfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  linfo.setLayoutCount = 1;
  linfo.pSetLayouts = &p.set_layout;
  linfo.pushConstantRangeCount = desc.push_constant_bytes ? 1 : 0;
  linfo.pPushConstantRanges = &range;
  vk_check(vkCreatePipelineLayout(dev, &linfo, nullptr, &p.layout), "pipeline layout for " + desc.shader);

  VkShaderModuleCreateInfo minfo{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  minfo.codeSize = spirv.word_count * 4;
  minfo.pCode = spirv.words;
  VkShaderModule module = VK_NULL_HANDLE;
  vk_check(vkCreateShaderModule(dev, &minfo, nullptr, &module), "shader module " + desc.shader);

  std::vector<VkSpecializationMapEntry> entries;
  std::vector<int32_t> values = desc.spec;
  for (uint32_t i = 0; i < desc.spec.size(); ++i) entries.push_back({i, i * 4, 4});
  if (desc.f16_bindings) {
    entries.push_back({kF16BindingsConstantId, uint32_t(values.size() * 4), 4});
    values.push_back(int32_t(desc.f16_bindings));
  }
  VkSpecializationInfo spec{uint32_t(entries.size()), entries.data(), values.size() * 4, values.data()};
  VkComputePipelineCreateInfo cinfo{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cinfo.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  cinfo.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cinfo.stage.module = module;
  cinfo.stage.pName = "main";
  cinfo.stage.pSpecializationInfo = &spec;
  cinfo.layout = p.layout;
  cinfo.flags = VK_PIPELINE_CREATE_DISPATCH_BASE_BIT;  // the recorder splits long dispatches (command.h)
  VkResult r = vkCreateComputePipelines(dev, cache_, 1, &cinfo, nullptr, &p.pipeline);
  vkDestroyShaderModule(dev, module, nullptr);
  vk_check(r, "compute pipeline " + desc.shader);
}

void PipelineStore::destroy(Pipeline& p) const {
  VkDevice dev = device_;
  vkDestroyPipeline(dev, p.pipeline, nullptr);
  vkDestroyPipelineLayout(dev, p.layout, nullptr);
  vkDestroyDescriptorSetLayout(dev, p.set_layout, nullptr);
}

}  // namespace vkpose
