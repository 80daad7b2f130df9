// The graph runtime. Models describe a graph of ops over typed tensors; compile() schedules it
// (topological order, dead nodes dropped), plans activation memory by lifetime, uploads the
// constants and records one command list that every run() replays. Models never see Vulkan.
#pragma once
#include <cstdint>
#include <functional>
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

// A stage of a graph (e.g. "swin", and inside it "stage1"): the ops added while its
// Graph::ScopeGuard lives belong to it and to the scopes around it. Program::scope_ms gives its
// GPU time; the profile names it by its path, the names of it and of the scopes around it joined
// by '.' ("swin.stage1"; a scope without a name adds none).
struct Scope {
  uint32_t id = UINT32_MAX;
  bool valid() const { return id != UINT32_MAX; }
};

struct CompileOptions {
  bool profile = false;  // per-dispatch timestamps
  // Constants through the staging buffer even where the host could write their device buffers
  // (the path of devices whose memory the host cannot map, tested on one whose memory it can).
  bool staged_upload = false;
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

// Writes a constant's desc.bytes() bytes at `dst`. compile() calls it once, straight into the
// device buffer where the host can write that (CPU devices, UMA GPUs), else into a host copy it
// uploads; then it drops the function and whatever the function holds.
using ConstantFill = std::function<void(void* dst)>;

class Program;

class Graph {
 public:
  Graph(Context& context, std::string name);
  ~Graph();

  // Inputs and outputs are addressed by their handles (Program::write_input, read_output); their
  // names label buffers and errors, and let small test graphs address them by name.
  Tensor input(const std::string& name, const TensorDesc& desc);
  // Copies `data` (desc.bytes() bytes).
  Tensor constant(const std::string& name, const TensorDesc& desc, const void* data);
  Tensor constant(const std::string& name, const Shape& shape, std::vector<float> data);
  // Its bytes made by `fill` when compile() uploads it: what the fill reads must outlive compile().
  Tensor constant(const std::string& name, const TensorDesc& desc, ConstantFill fill);
  std::vector<Tensor> add(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name = "");
  Tensor add1(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name = "");
  // Makes `t` a graph output (a tensor made an output again keeps its first name).
  void output(const std::string& name, Tensor t);

  const TensorDesc& desc(Tensor t) const;

  // The scope `name` inside the current one, current until the guard is destroyed.
  class ScopeGuard {
   public:
    ~ScopeGuard();
    ScopeGuard(const ScopeGuard&) = delete;
    ScopeGuard& operator=(const ScopeGuard&) = delete;
    Scope scope() const { return scope_; }

   private:
    friend class Graph;
    ScopeGuard(Graph& g, Scope scope, int saved) : g_(g), scope_(scope), saved_(saved) {}
    Graph& g_;
    Scope scope_;
    int saved_;
  };
  [[nodiscard]] ScopeGuard scope(const std::string& name);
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
    ConstantFill fill;  // constants only, until compile() uploads and releases it
  };
  struct Node {
    std::unique_ptr<Op> op;
    std::string label;
    int scope = -1;
    std::vector<uint32_t> inputs, outputs, scratch;
  };
  Tensor new_tensor(TensorInfo info);
  const TensorInfo& info(Tensor t) const;
  const std::string& scope_path(int scope) const;

  struct ScopeInfo {
    std::string path;
    int parent = -1;
  };
  Context& context_;
  std::string name_;
  std::vector<ScopeInfo> scopes_;
  int current_scope_ = -1;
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

// A compiled graph, addressed by the graph's input and output handles (or, for small test
// graphs, by their names: the same calls after a lookup).
class Program {
 public:
  ~Program();
  void write_input(Tensor input, const void* data, size_t bytes);
  template <class T>
  void write_input(Tensor input, const std::vector<T>& v) { write_input(input, v.data(), v.size() * sizeof(T)); }
  void run(uint64_t timeout_ns = CommandList::default_timeout_ns());
  void read_output(Tensor output, void* data, size_t bytes) const;
  std::vector<float> output_f32(Tensor output) const;  // f32 or f16 outputs, as f32
  const TensorDesc& output_desc(Tensor output) const;

  void write_input(const std::string& name, const void* data, size_t bytes) { write_input(input_named(name), data, bytes); }
  template <class T>
  void write_input(const std::string& name, const std::vector<T>& v) { write_input(input_named(name), v); }
  void read_output(const std::string& name, void* data, size_t bytes) const { read_output(output_named(name), data, bytes); }
  std::vector<float> output_f32(const std::string& name) const { return output_f32(output_named(name)); }
  const TensorDesc& output_desc(const std::string& name) const { return output_desc(output_named(name)); }

  Profile profile() const { return commands_->profile(); }
  // The last run's GPU time of the dispatches of `scope` and the scopes inside it (profiling:
  // CompileOptions::profile; 0 without).
  double scope_ms(Scope scope) const;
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
    std::string name;
    TensorDesc desc;
    Buffer device, staging;
  };
  const Io& input_io(Tensor t) const;
  const Io& output_io(Tensor t) const;
  Tensor input_named(const std::string& name) const;
  Tensor output_named(const std::string& name) const;

  Context& context_;
  std::vector<Buffer> constants_;
  Buffer arena_;
  std::map<uint32_t, Io> inputs_, outputs_;  // by tensor id
  std::vector<int> scope_parent_;            // the graph's scope tree
  std::vector<int> dispatch_scope_;          // the scope of each recorded dispatch (-1: none)
  std::unique_ptr<CommandList> commands_;
  MemoryPlanStats memory_;
  std::vector<std::string> schedule_;
};

}  // namespace vkpose
