// Compute pipelines created from the embedded SPIR-V, memoised per (shader, specialization),
// many at once in parallel when asked, and a VkPipelineCache persisted under $XDG_CACHE_HOME/vkpose
// (off with VKPOSE_NO_PIPELINE_CACHE=1).
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "engine/pipeline_desc.h"
#include "engine/requirements.h"

namespace vkpose {

struct DeviceCaps;
class StartupTrace;
struct ShaderModuleData;

struct Pipeline {
  PipelineDesc desc;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  KernelNeeds needs;
  uint32_t local_size_x() const { return uint32_t(desc.spec.at(0)); }
};

class PipelineStore {
 public:
  // Checks pipelines against `caps` as it is at each request (a Context narrows its record in
  // place) and reports their creation to `trace`.
  PipelineStore(VkDevice device, const DeviceCaps& caps, StartupTrace& trace);
  ~PipelineStore();  // writes the pipeline cache back when it grew
  PipelineStore(const PipelineStore&) = delete;
  PipelineStore& operator=(const PipelineStore&) = delete;

  // Thread-safe; the reference stays valid. Checks the pipeline's needs against the context's
  // (possibly narrowed) capabilities on every call, and throws naming the device, the kernel and
  // what is missing (engine/requirements.h).
  const Pipeline& get(const PipelineDesc& desc);
  // Creates those of `descs` not made yet, on up to hardware_concurrency threads at once (a CPU
  // driver compiles each for tens of milliseconds). Returns how many it made. Never throws for a
  // pipeline the device cannot run or the driver fails to create: get() throws that error when it
  // is asked for that pipeline, as if prepare() had not run.
  size_t prepare(const std::vector<PipelineDesc>& descs);
  size_t size() const { return pipelines_.size(); }
  // How many get() had to create itself: pipelines no prepare() had made (0 after a
  // Graph::compile whose planning pass saw every pipeline its recording asks for).
  size_t created_on_request() const { return created_on_request_; }
  // Where the cache lives ("" when disabled), and whether a valid one was loaded.
  const std::string& cache_path() const { return cache_path_; }
  bool cache_loaded() const { return cache_loaded_; }

 private:
  std::unique_ptr<Pipeline> create(const PipelineDesc& desc) const;  // thread-safe, unlocked
  void create_objects(Pipeline& p, const ShaderModuleData& spirv) const;  // layouts and pipeline
  void destroy(Pipeline& p) const;
  std::vector<uint8_t> load_cache_file() const;
  void save_cache_file() const;

  VkDevice device_;
  const DeviceCaps& caps_;
  StartupTrace& trace_;
  std::mutex mutex_;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  std::string cache_path_;
  bool cache_loaded_ = false;
  bool created_any_ = false;
  size_t created_on_request_ = 0;
  std::map<PipelineDesc, std::unique_ptr<Pipeline>> pipelines_;
};

}  // namespace vkpose
