// The graph runtime. Models describe a graph of ops over typed tensors; compile() schedules it
// (topological order, dead nodes dropped), plans activation memory by lifetime, uploads the
// constants and records one command list that every run() replays. Models never see Vulkan.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/command.h"
#include "engine/memory.h"
#include "engine/op.h"
#include "engine/tensor.h"

namespace vkpose {

class Context;

struct Tensor {
  uint32_t id = UINT32_MAX;
  bool valid() const { return id != UINT32_MAX; }
};

struct CompileOptions {
  bool profile = false;  // per-dispatch timestamps
};

struct MemoryPlanStats {
  uint64_t arena_bytes = 0;          // one frame's intermediates after lifetime-based reuse
  uint64_t intermediate_bytes = 0;   // the same without reuse
  uint64_t constant_bytes = 0;       // weights
  uint64_t io_bytes = 0;             // graph inputs and outputs (device side)
  uint64_t device_peak_bytes = 0;    // allocator high-water mark, all device buffers
  uint64_t staging_peak_bytes = 0;   // the same for host-visible staging (the weight upload's chunk)
};

// The weight upload's staging buffer holds at most this much at a time.
inline constexpr uint64_t kUploadChunkBytes = 16ull << 20;

class Program;

class Graph {
 public:
  Graph(Context& context, std::string name);
  ~Graph();

  Tensor input(const std::string& name, const TensorDesc& desc);
  // Copies `data` (desc.bytes() bytes).
  Tensor constant(const std::string& name, const TensorDesc& desc, const void* data);
  Tensor constant(const std::string& name, const Shape& shape, const std::vector<float>& data);
  std::vector<Tensor> add(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name = "");
  Tensor add1(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name = "");
  void output(const std::string& name, Tensor t);

  const TensorDesc& desc(Tensor t) const;
  void set_scope(std::string scope) { scope_ = std::move(scope); }
  // The dtype (F32 or F16) in which ops added from now on store their float outputs, where their
  // kernels can (Op::writes_f16; others keep f32). Inputs and constants keep their own dtype.
  void set_float_storage(DType dtype);
  DType float_storage() const { return float_storage_; }
  const std::string& name() const { return name_; }
  Context& context() { return context_; }

  std::unique_ptr<Program> compile(const CompileOptions& options = {});

 private:
  friend class Program;
  void check_device_budget(uint64_t arena_bytes, const std::vector<bool>& used, const std::vector<bool>& is_output) const;
  enum class Kind { Input, Constant, Intermediate };
  struct TensorInfo {
    TensorDesc desc;
    Kind kind = Kind::Intermediate;
    std::string name;
    int producer = -1;
    std::vector<uint8_t> data;  // constants only, until compile() uploads and releases it
  };
  struct Node {
    std::unique_ptr<Op> op;
    std::string label, scope;
    std::vector<uint32_t> inputs, outputs, scratch;
  };
  Tensor new_tensor(TensorInfo info);
  const TensorInfo& info(Tensor t) const;

  Context& context_;
  std::string name_, scope_;
  DType float_storage_ = DType::F32;
  std::vector<TensorInfo> tensors_;
  std::vector<Node> nodes_;
  std::vector<std::pair<std::string, uint32_t>> outputs_;
};

// The graph's float storage set to `dtype` for the scope's lifetime, then restored (e.g. a stage
// that must stay f32 inside an fp16 network).
class FloatStorageScope {
 public:
  FloatStorageScope(Graph& g, DType dtype) : g_(g), saved_(g.float_storage()) { g.set_float_storage(dtype); }
  ~FloatStorageScope() { g_.set_float_storage(saved_); }
  FloatStorageScope(const FloatStorageScope&) = delete;
  FloatStorageScope& operator=(const FloatStorageScope&) = delete;

 private:
  Graph& g_;
  DType saved_;
};

class Program {
 public:
  ~Program();
  void write_input(const std::string& name, const void* data, size_t bytes);
  template <class T>
  void write_input(const std::string& name, const std::vector<T>& v) { write_input(name, v.data(), v.size() * sizeof(T)); }
  void run(uint64_t timeout_ns = CommandList::default_timeout_ns());
  void read_output(const std::string& name, void* data, size_t bytes) const;
  std::vector<float> output_f32(const std::string& name) const;  // f32 or f16 outputs, as f32
  const TensorDesc& output_desc(const std::string& name) const;

  Profile profile() const { return commands_->profile(); }
  const MemoryPlanStats& memory() const { return memory_; }
  size_t dispatch_count() const { return commands_->dispatch_count(); }
  uint64_t barrier_count() const { return commands_->barrier_count(); }
  size_t submission_count() const { return commands_->submission_count(); }  // batches per run (work budget)
  size_t chunked_dispatch_count() const { return commands_->chunked_dispatch_count(); }
  const std::vector<std::string>& schedule() const { return schedule_; }  // node labels in order

 private:
  friend class Graph;
  explicit Program(Context& context) : context_(context) {}
  struct Io {
    TensorDesc desc;
    Buffer device, staging;
  };
  Context& context_;
  std::vector<Buffer> constants_;
  Buffer arena_;
  std::map<std::string, Io> inputs_, outputs_;
  std::unique_ptr<CommandList> commands_;
  MemoryPlanStats memory_;
  std::vector<std::string> schedule_;
};

}  // namespace vkpose
