#include "engine/graph.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <future>
#include <optional>
#include <queue>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/half.h"
#include "engine/pipeline.h"

namespace vkpose {
namespace {
uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

struct Lifetime {
  uint32_t tensor;
  uint64_t bytes;
  int first, last;
  uint64_t offset = 0;
};

// Greedy-by-size placement: the largest tensors are placed first, each at the lowest offset
// that does not overlap any placed tensor alive at the same time. Returns the arena size.
uint64_t place(std::vector<Lifetime>& items) {
  std::vector<size_t> order(items.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return items[a].bytes > items[b].bytes; });
  std::vector<size_t> placed;
  uint64_t arena = 0;
  for (size_t i : order) {
    Lifetime& t = items[i];
    std::vector<std::pair<uint64_t, uint64_t>> busy;
    for (size_t j : placed) {
      const Lifetime& o = items[j];
      if (o.first <= t.last && t.first <= o.last) busy.push_back({o.offset, o.offset + o.bytes});
    }
    std::sort(busy.begin(), busy.end());
    uint64_t offset = 0;
    for (auto [b, e] : busy) {
      if (offset + t.bytes <= b) break;
      offset = std::max(offset, e);
    }
    t.offset = offset;
    arena = std::max(arena, offset + t.bytes);
    placed.push_back(i);
  }
  return arena;
}
}  // namespace

Graph::Graph(Context& context, std::string name) : context_(context), name_(std::move(name)) {}
Graph::~Graph() = default;

Tensor Graph::new_tensor(TensorInfo info) {
  if (info.desc.numel() <= 0)
    throw Error("graph '" + name_ + "': tensor '" + info.name + "' has empty shape " + info.desc.str());
  tensors_.push_back(std::move(info));
  return Tensor{uint32_t(tensors_.size() - 1)};
}

const Graph::TensorInfo& Graph::info(Tensor t) const {
  if (!t.valid() || t.id >= tensors_.size()) throw Error("graph '" + name_ + "': invalid tensor handle");
  return tensors_[t.id];
}

const TensorDesc& Graph::desc(Tensor t) const { return info(t).desc; }

Graph::ScopeGuard Graph::scope(const std::string& name) {
  const std::string& outer = scope_path(current_scope_);
  scopes_.push_back({outer.empty() || name.empty() ? outer + name : outer + "." + name, current_scope_});
  const int saved = current_scope_;
  current_scope_ = int(scopes_.size() - 1);
  return ScopeGuard(*this, Scope{uint32_t(current_scope_)}, saved);
}

Graph::ScopeGuard::~ScopeGuard() { g_.current_scope_ = saved_; }

const std::string& Graph::scope_path(int scope) const {
  static const std::string none;
  return scope < 0 ? none : scopes_[size_t(scope)].path;
}

Tensor Graph::input(const std::string& name, const TensorDesc& desc) {
  for (const auto& t : tensors_)
    if (t.kind == Kind::Input && t.name == name) throw Error("graph '" + name_ + "': duplicate input '" + name + "'");
  return new_tensor({desc, Kind::Input, name, -1, {}});
}

Tensor Graph::constant(const std::string& name, const TensorDesc& desc, const void* data) {
  const uint8_t* bytes = static_cast<const uint8_t*>(data);
  auto copy = std::make_shared<const std::vector<uint8_t>>(bytes, bytes + desc.bytes());
  return constant(name, desc, [copy](void* dst) { std::memcpy(dst, copy->data(), copy->size()); });
}

Tensor Graph::constant(const std::string& name, const Shape& shape, std::vector<float> data) {
  TensorDesc d{DType::F32, shape};
  if (int64_t(data.size()) != d.numel())
    throw Error("graph '" + name_ + "': constant '" + name + "' has " + std::to_string(data.size()) +
                " values for shape " + shape_str(shape));
  auto values = std::make_shared<const std::vector<float>>(std::move(data));
  return constant(name, d, [values](void* dst) { std::memcpy(dst, values->data(), values->size() * 4); });
}

Tensor Graph::constant(const std::string& name, const TensorDesc& desc, ConstantFill fill) {
  if (!fill) throw Error("graph '" + name_ + "': constant '" + name + "' has no fill");
  TensorInfo t{desc, Kind::Constant, name, -1, {}};
  t.fill = std::move(fill);
  return new_tensor(std::move(t));
}

std::vector<Tensor> Graph::add(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name) {
  Node node;
  node.label = op->kind() + (name.empty() ? "" : " '" + name + "'");
  node.scope = current_scope_;
  std::vector<TensorDesc> in;
  for (Tensor t : inputs) {
    in.push_back(desc(t));
    node.inputs.push_back(t.id);
  }
  std::vector<TensorDesc> out;
  try {
    out = op->infer(in);  // static shape inference: mismatches fail here, before any GPU work
  } catch (const Error& e) {
    const std::string& scope = scope_path(current_scope_);
    throw Error("graph '" + name_ + "'" + (scope.empty() ? "" : " [" + scope + "]") + ", node " +
                std::to_string(nodes_.size()) + ": " + e.what());
  }
  if (float_storage_ != DType::F32 && op->writes_f16())
    for (TensorDesc& d : out)
      if (d.dtype == DType::F32) d.dtype = float_storage_;
  std::vector<Tensor> result;
  for (size_t i = 0; i < out.size(); ++i) {
    Tensor t = new_tensor({out[i], Kind::Intermediate, node.label + ":" + std::to_string(i), int(nodes_.size()), {}});
    node.outputs.push_back(t.id);
    result.push_back(t);
  }
  for (const TensorDesc& d : op->scratch(in)) {
    Tensor t = new_tensor({d, Kind::Intermediate, node.label + ":scratch", int(nodes_.size()), {}});
    node.scratch.push_back(t.id);
  }
  node.op = std::move(op);
  nodes_.push_back(std::move(node));
  return result;
}

void Graph::set_float_storage(DType dtype) {
  if (!is_float(dtype))
    throw Error("graph '" + name_ + "': float storage must be f32 or f16, not " + dtype_name(dtype));
  float_storage_ = dtype;
}

Tensor Graph::add1(std::unique_ptr<Op> op, const std::vector<Tensor>& inputs, const std::string& name) {
  auto out = add(std::move(op), inputs, name);
  if (out.size() != 1) throw Error("graph '" + name_ + "': op has " + std::to_string(out.size()) + " outputs, expected 1");
  return out[0];
}

void Graph::output(const std::string& name, Tensor t) {
  info(t);
  for (const auto& o : outputs_) {
    if (o.second == t.id) return;
    if (o.first == name) throw Error("graph '" + name_ + "': duplicate output '" + name + "'");
  }
  outputs_.push_back({name, t.id});
}

// Before anything is allocated: the program's device memory (activations, the constants it uses,
// inputs and outputs) must fit what the allocator's budget leaves, else OutOfDeviceMemory naming
// the need (a caller may retry with a leaner graph; nothing was allocated or compiled).
void Graph::check_device_budget(uint64_t arena_bytes, const std::vector<bool>& used,
                                const std::vector<bool>& is_output) const {
  const Allocator& alloc = context_.allocator();
  const uint64_t budget = alloc.device_budget();
  if (!budget) return;
  uint64_t constants = 0, io = 0, largest = 0;
  std::string largest_name;
  for (uint32_t t = 0; t < tensors_.size(); ++t) {
    const uint64_t bytes = alloc.reserved_bytes(tensors_[t].desc.bytes());
    const bool constant = tensors_[t].kind == Kind::Constant && used[t];
    const bool io_buffer = tensors_[t].kind == Kind::Input || (is_output[t] && tensors_[t].kind == Kind::Intermediate);
    if (constant) constants += bytes;
    if (io_buffer) io += bytes;
    if ((constant || io_buffer) && bytes > largest) largest = bytes, largest_name = tensors_[t].name;
  }
  const uint64_t in_use = alloc.stats(MemoryKind::Device).in_use;
  if (in_use + arena_bytes + constants + io <= budget) return;
  auto mib = [](uint64_t b) { char s[32]; std::snprintf(s, sizeof s, "%.1f MiB", b / 1048576.0); return std::string(s); };
  throw_vk_error(VK_ERROR_OUT_OF_DEVICE_MEMORY,
                 "graph '" + name_ + "' needs " + mib(arena_bytes + constants + io) + " of device memory (weights " +
                     mib(constants) + ", activations " + mib(arena_bytes) + ", inputs and outputs " + mib(io) +
                     (largest_name.empty() ? "" : "; the largest buffer: '" + largest_name + "', " + mib(largest)) +
                     "); the budget of " + mib(budget) + " leaves " + mib(in_use < budget ? budget - in_use : 0));
}

std::unique_ptr<Program> Graph::compile(const CompileOptions& options) {
  if (outputs_.empty()) throw Error("graph '" + name_ + "' has no outputs");
  std::unique_ptr<Program> prog(new Program(context_));
  std::optional<TracePhase> plan_phase(std::in_place, context_.trace(), "schedule and memory plan");
  Allocator& alloc = context_.allocator();
  const uint64_t align = alloc.alignment();

  // 1. Live nodes (those an output depends on), in topological order; among ready nodes the one
  //    added first goes first, which keeps the model author's order where it is valid.
  std::vector<bool> live(nodes_.size(), false);
  std::vector<int> stack;
  for (const auto& o : outputs_)
    if (tensors_[o.second].producer >= 0) stack.push_back(tensors_[o.second].producer);
  while (!stack.empty()) {
    int n = stack.back();
    stack.pop_back();
    if (live[n]) continue;
    live[n] = true;
    for (uint32_t t : nodes_[n].inputs)
      if (tensors_[t].producer >= 0) stack.push_back(tensors_[t].producer);
  }
  std::vector<int> waiting(nodes_.size(), 0);
  std::vector<std::vector<int>> consumers(nodes_.size());
  for (size_t n = 0; n < nodes_.size(); ++n) {
    if (!live[n]) continue;
    for (uint32_t t : nodes_[n].inputs)
      if (int p = tensors_[t].producer; p >= 0) {
        ++waiting[n];
        consumers[p].push_back(int(n));
      }
  }
  std::priority_queue<int, std::vector<int>, std::greater<int>> ready;
  for (size_t n = 0; n < nodes_.size(); ++n)
    if (live[n] && waiting[n] == 0) ready.push(int(n));
  std::vector<int> order;
  while (!ready.empty()) {
    int n = ready.top();
    ready.pop();
    order.push_back(n);
    for (int c : consumers[n])
      if (--waiting[c] == 0) ready.push(c);
  }

  // 2. Memory plan for intermediates; graph outputs get buffers of their own.
  std::vector<int> step(nodes_.size(), -1);
  for (size_t s = 0; s < order.size(); ++s) step[order[s]] = int(s);
  std::vector<bool> is_output(tensors_.size(), false);
  for (const auto& o : outputs_) is_output[o.second] = true;
  std::vector<Lifetime> lifetimes;
  std::vector<int> lifetime_of(tensors_.size(), -1);
  for (int n : order)
    for (const auto* list : {&nodes_[n].outputs, &nodes_[n].scratch})
      for (uint32_t t : *list)
        if (!is_output[t]) {
          lifetime_of[t] = int(lifetimes.size());
          lifetimes.push_back({t, alloc.reserved_bytes(tensors_[t].desc.bytes()), step[n], step[n]});
        }
  for (int n : order)
    for (uint32_t t : nodes_[n].inputs)
      if (lifetime_of[t] >= 0) lifetimes[lifetime_of[t]].last = std::max(lifetimes[lifetime_of[t]].last, step[n]);
  for (const auto& l : lifetimes) prog->memory_.intermediate_bytes += l.bytes;
  prog->memory_.arena_bytes = place(lifetimes);
  std::vector<bool> used(tensors_.size(), false);  // read by a live node, or a graph output
  for (int n : order)
    for (uint32_t t : nodes_[n].inputs) used[t] = true;
  for (const auto& o : outputs_) used[o.second] = true;
  check_device_budget(prog->memory_.arena_bytes, used, is_output);
  if (prog->memory_.arena_bytes)
    prog->arena_ = alloc.allocate(prog->memory_.arena_bytes, MemoryKind::Device, "activations of '" + name_ + "'");

  plan_phase.reset();

  // 3. Constants: their device buffers now, their bytes in step 6.
  std::vector<BufferRegion> region(tensors_.size());
  std::vector<uint32_t> used_constants;
  for (uint32_t t = 0; t < tensors_.size(); ++t)
    if (tensors_[t].kind == Kind::Constant && used[t]) {
      if (!tensors_[t].fill)
        throw Error("graph '" + name_ + "': constant '" + tensors_[t].name +
                    "' has no data: compile() uploads the constants once and releases them");
      used_constants.push_back(t);
      prog->constants_.push_back(alloc.allocate(tensors_[t].desc.bytes(), MemoryKind::Device, "weight '" + tensors_[t].name + "'"));
      region[t] = prog->constants_.back().region();
    }
  // 4. Inputs and outputs: device buffers plus persistent host-visible staging.
  for (uint32_t t = 0; t < tensors_.size(); ++t)
    if (tensors_[t].kind == Kind::Input) {
      Program::Io io{tensors_[t].name, tensors_[t].desc,
                     alloc.allocate(tensors_[t].desc.bytes(), MemoryKind::Device, "input '" + tensors_[t].name + "'"),
                     alloc.allocate(tensors_[t].desc.bytes(), MemoryKind::Staging, "input '" + tensors_[t].name + "'")};
      region[t] = io.device.region();
      prog->memory_.io_bytes += tensors_[t].desc.bytes();
      prog->inputs_.emplace(t, std::move(io));
    }
  for (const auto& [name, t] : outputs_) {
    Program::Io io{name, tensors_[t].desc, {},
                   alloc.allocate(tensors_[t].desc.bytes(), MemoryKind::Staging, "output '" + name + "'")};
    if (tensors_[t].kind == Kind::Intermediate) {
      io.device = alloc.allocate(tensors_[t].desc.bytes(), MemoryKind::Device, "output '" + name + "'");
      region[t] = io.device.region();
      prog->memory_.io_bytes += tensors_[t].desc.bytes();
    }
    prog->outputs_.emplace(t, std::move(io));
  }
  for (const auto& l : lifetimes) region[l.tensor] = prog->arena_.region().sub(l.offset, tensors_[l.tensor].desc.bytes());

  // 5. A planning pass runs every node's record() without recording anything, to learn the
  //    pipelines the program needs; they are created on other threads (a CPU driver compiles
  //    each for tens of milliseconds) while this one fills the constants. The pass stops at the
  //    first node that throws, whose error the recording (step 7) repeats.
  prog->commands_ = std::make_unique<CommandList>(context_, name_, options.profile);
  CommandList& cmd = *prog->commands_;
  auto record_node = [&](const Node& node, std::vector<PipelineDesc>* planned) {
    RecordContext rc{context_, cmd, node.label, node.op->kind(), scope_path(node.scope), {}, {}, {}, {}};
    rc.planned = planned;
    for (uint32_t t : node.inputs) {
      rc.in_desc.push_back(tensors_[t].desc);
      rc.in.push_back(region[t]);
    }
    for (uint32_t t : node.outputs) {
      rc.out_desc.push_back(tensors_[t].desc);
      rc.out.push_back(region[t]);
    }
    for (uint32_t t : node.scratch) {
      rc.scratch_desc.push_back(tensors_[t].desc);
      rc.scratch.push_back(region[t]);
    }
    node.op->record(rc);
  };
  std::vector<PipelineDesc> planned;
  try {
    for (int n : order) record_node(nodes_[n], &planned);
  } catch (const Error&) {
    // The recording below throws it again, at the same node, after what comes before it.
  }
  PipelineStore& pipelines = context_.pipelines();
  // The future's destructor waits for the pipelines, also when the upload throws.
  std::future<size_t> pipelines_made = std::async(std::launch::async, [&] { return pipelines.prepare(planned); });

  // 6. The constants' bytes: each fill writes straight into its device buffer where the host can
  //    write that; otherwise into a host copy that goes through a staging buffer of at most
  //    kUploadChunkBytes, reused chunk after chunk (a tensor larger than a chunk goes in pieces).
  //    Each fill is dropped once done, so the weights are never held three times.
  if (!used_constants.empty()) {
    TracePhase phase(context_.trace(), "weight upload");
    Buffer staging;
    std::unique_ptr<CommandList> upload;
    uint64_t chunk = 0, filled = 0;
    auto flush = [&] {
      upload->run();
      upload = std::make_unique<CommandList>(context_, name_ + " weight upload", false);
      filled = 0;
    };
    for (size_t i = 0; i < used_constants.size(); ++i) {
      TensorInfo& ti = tensors_[used_constants[i]];
      const Buffer& dst = prog->constants_[i];
      const uint64_t bytes = ti.desc.bytes();
      if (dst.host_writable() && !options.staged_upload) {
        ti.fill(dst.mapped());
      } else {
        if (!upload) {
          uint64_t rest = 0;
          for (size_t j = i; j < used_constants.size(); ++j) rest += alloc.reserved_bytes(tensors_[used_constants[j]].desc.bytes());
          chunk = std::min<uint64_t>(rest, kUploadChunkBytes);
          staging = alloc.allocate(chunk, MemoryKind::Staging, "weight upload for '" + name_ + "'");
          upload = std::make_unique<CommandList>(context_, name_ + " weight upload", false);
        }
        std::vector<uint8_t> host(bytes);
        ti.fill(host.data());
        for (uint64_t done = 0; done < bytes;) {
          if (filled == chunk) flush();
          const uint64_t n = std::min<uint64_t>(bytes - done, chunk - filled);
          BufferRegion src = staging.region().sub(filled, n);
          std::memcpy(src.mapped, host.data() + done, n);
          upload->copy(src, dst.region().sub(done, n), "weight '" + ti.name + "'");
          filled += align_up(n, align);  // chunk and filled stay multiples of align: this fits
          done += n;
        }
      }
      prog->memory_.constant_bytes += bytes;
      ti.fill = nullptr;
    }
    if (filled) upload->run();
  }

  // 7. Record once: upload inputs, every node, read back outputs.
  TracePhase record_phase(context_.trace(), "record (waits for the pipelines)");
  pipelines_made.get();
  for (auto& [t, io] : prog->inputs_) cmd.copy(io.staging.region(), io.device.region(), "input '" + io.name + "'");
  for (const ScopeInfo& s : scopes_) prog->scope_parent_.push_back(s.parent);
  for (int n : order) {
    const Node& node = nodes_[n];
    try {
      record_node(node, nullptr);
    } catch (const Error& e) {
      throw Error("graph '" + name_ + "', " + node.label + ": " + e.what());
    }
    prog->dispatch_scope_.resize(cmd.dispatch_count(), node.scope);
    prog->schedule_.push_back(node.label);
  }
  for (const auto& [name, t] : outputs_) cmd.copy(region[t], prog->outputs_.at(t).staging.region(), "output '" + name + "'");
  cmd.finish();
  prog->memory_.device_peak_bytes = alloc.stats(MemoryKind::Device).peak;
  prog->memory_.staging_peak_bytes = alloc.stats(MemoryKind::Staging).peak;
  return prog;
}

Program::~Program() = default;

const Program::Io& Program::input_io(Tensor t) const {
  auto it = inputs_.find(t.id);
  if (it == inputs_.end()) throw Error("tensor " + std::to_string(t.id) + " is not an input of the graph");
  return it->second;
}

const Program::Io& Program::output_io(Tensor t) const {
  auto it = outputs_.find(t.id);
  if (it == outputs_.end()) throw Error("tensor " + std::to_string(t.id) + " is not an output of the graph");
  return it->second;
}

Tensor Program::input_named(const std::string& name) const {
  for (const auto& [t, io] : inputs_)
    if (io.name == name) return Tensor{t};
  throw Error("no graph input named '" + name + "'");
}

Tensor Program::output_named(const std::string& name) const {
  for (const auto& [t, io] : outputs_)
    if (io.name == name) return Tensor{t};
  throw Error("no graph output named '" + name + "'");
}

void Program::write_input(Tensor input, const void* data, size_t bytes) {
  const Io& io = input_io(input);
  if (bytes != io.desc.bytes())
    throw Error("input '" + io.name + "' expects " + io.desc.str() + " (" + std::to_string(io.desc.bytes()) +
                " bytes), got " + std::to_string(bytes) + " bytes");
  std::memcpy(io.staging.mapped(), data, bytes);
}

void Program::run(uint64_t timeout_ns) { commands_->run(timeout_ns); }

const TensorDesc& Program::output_desc(Tensor output) const { return output_io(output).desc; }

void Program::read_output(Tensor output, void* data, size_t bytes) const {
  const Io& io = output_io(output);
  if (bytes != io.desc.bytes())
    throw Error("output '" + io.name + "' is " + io.desc.str() + " (" + std::to_string(io.desc.bytes()) +
                " bytes), asked for " + std::to_string(bytes) + " bytes");
  std::memcpy(data, io.staging.mapped(), bytes);
}

std::vector<float> Program::output_f32(Tensor output) const {
  const Io& io = output_io(output);
  const TensorDesc& d = io.desc;
  if (d.dtype == DType::F16) {
    std::vector<uint16_t> h(size_t(d.numel()));
    read_output(output, h.data(), h.size() * 2);
    return from_half(h);
  }
  if (d.dtype != DType::F32) throw Error("output '" + io.name + "' is " + d.str() + ", not f32 or f16");
  std::vector<float> v(size_t(d.numel()));
  read_output(output, v.data(), v.size() * 4);
  return v;
}

double Program::scope_ms(Scope scope) const {
  if (!scope.valid() || scope.id >= scope_parent_.size()) throw Error("scope " + std::to_string(scope.id) + " is not a scope of the graph");
  const Profile p = profile();
  double ms = 0;
  for (size_t i = 0; i < p.dispatches.size() && i < dispatch_scope_.size(); ++i)
    for (int s = dispatch_scope_[i]; s >= 0; s = scope_parent_[size_t(s)])
      if (s == int(scope.id)) {
        ms += p.dispatches[i].ms;
        break;
      }
  return ms;
}

}  // namespace vkpose
