// The interface every graph node implements. An op infers its output shapes (throwing an Error
// that names the op and the shapes when its inputs do not fit) and records its dispatches; the
// recorder takes care of barriers, the graph of memory.
#pragma once
#include <array>
#include <deque>
#include <string>
#include <vector>

#include "engine/command.h"
#include "engine/memory.h"
#include "engine/pipeline.h"
#include "engine/tensor.h"

namespace vkpose {

class Context;

struct RecordContext {
  Context& context;
  CommandList& commands;  // record only through dispatch(), copy() and fill_zero() below
  std::string label;  // op kind + node name, for errors
  std::string kind;   // what the profile aggregates by; an op may refine it (e.g. "conv2d_3x3")
  std::string scope;
  std::vector<TensorDesc> in_desc, out_desc, scratch_desc;
  std::vector<BufferRegion> in, out, scratch;
  // Set in the planning pass Graph::compile makes before recording, to create every pipeline
  // the program needs at once: pipeline() lists each request and returns a placeholder, and
  // dispatch(), copy() and fill_zero() record nothing.
  std::vector<PipelineDesc>* planned = nullptr;

  const Pipeline& pipeline(const PipelineDesc& desc);
  template <class Push>
  void dispatch(const Pipeline& p, const std::vector<Binding>& bindings, const Push& push,
                std::array<uint32_t, 3> groups, double flops) {
    static_assert(sizeof(Push) <= 128, "push constants must fit the guaranteed 128 bytes");
    if (!planned) commands.dispatch(p, bindings, &push, sizeof(Push), groups, {kind, scope, flops});
  }
  void copy(const BufferRegion& src, const BufferRegion& dst, const std::string& what);
  void fill_zero(const BufferRegion& dst, const std::string& what);

  std::deque<Pipeline> placeholders;  // what pipeline() returned in the planning pass
};

class Op {
 public:
  virtual ~Op() = default;
  virtual std::string kind() const = 0;
  virtual std::vector<TensorDesc> infer(const std::vector<TensorDesc>& inputs) const = 0;
  // Workspace the op needs while it runs (planned in the activation arena, alive for this node
  // only).
  virtual std::vector<TensorDesc> scratch(const std::vector<TensorDesc>& inputs) const { return {}; }
  virtual void record(RecordContext& ctx) const = 0;
  // Whether the op's kernels can store its float outputs as fp16 (their `.f16` modules): the
  // graph then gives those outputs its float storage dtype (Graph::set_float_storage).
  virtual bool writes_f16() const { return false; }
};

// Helpers for infer(): throw an Error "<op>: <what> (got <shapes>)".
[[noreturn]] void shape_error(const std::string& op, const std::string& what, const std::vector<TensorDesc>& inputs);
void expect_inputs(const std::string& op, const std::vector<TensorDesc>& inputs, size_t count);
void expect_dtype(const std::string& op, const std::vector<TensorDesc>& inputs, size_t index, DType dtype);
void expect_float(const std::string& op, const std::vector<TensorDesc>& inputs, size_t index);  // F32 or F16

inline uint32_t div_up(int64_t a, int64_t b) { return uint32_t((a + b - 1) / b); }

}  // namespace vkpose
