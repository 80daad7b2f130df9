// Which kernel configurations to prefer on a class of device: one record per device class
// (lavapipe by Mesa release, each device profile, and a default for GPUs without a record),
// chosen once from the capability record (engine/device.h). Ops and the build policy read their
// choices here and nowhere test the device's type or driver. The rules give every shape a
// configuration; the per-shape maps hold choices that replace the rule for those shapes (a
// tuning's measured winners, engine/tuning.h): a choice is the shape's entry, else the rule.
#pragma once
#include <compare>
#include <cstdint>
#include <map>
#include <string>

namespace vkpose {

struct DeviceCaps;

// The problem a GEMM tile is chosen for: per batch entry C[M, N] over K = taps * channels.
struct GemmShape {
  int64_t M = 0, N = 0, K = 0;
  int64_t taps = 1;   // kh * kw of an implicit convolution, 1 for a dense GEMM
  int64_t batch = 1;  // independent problems of one dispatch
  auto operator<=>(const GemmShape&) const = default;
};

// Register tile of the GEMM kernel: each invocation owns TM rows x TN4 vec4 columns, XC
// invocations along N and LOCAL / XC along M form a workgroup, UNROLL k-steps per loop trip.
// Chosen per device class and problem (engine/ops/gemm.cpp has the rules and measurements).
// VKPOSE_GEMM_TILE=TMxTN4xXCxLOCALxUNROLL overrides every choice (for tuning with tools/bench).
struct GemmTiling {
  int tm = 16, tn4 = 4, xc = 8, local = 64, unroll = 2;
  static GemmTiling for_device(const DeviceCaps& caps);  // the tile of large square problems
  static GemmTiling for_problem(const DeviceCaps& caps, const GemmShape& shape);
  int64_t rows() const { return int64_t(local / xc) * tm; }  // of C per workgroup
  int64_t cols() const { return int64_t(xc) * tn4 * 4; }
  std::string str() const;
  bool operator==(const GemmTiling&) const = default;
};

// How kernels read their read-only operands (engine/ops/read_path.h): uniform texel buffers or
// storage buffers. A preference: a device without the texel formats, or an operand larger than
// maxTexelBufferElements, takes storage buffers whatever is preferred.
enum class ReadPath { Texel, Storage };

// The rule that picks a GEMM tile for a shape (engine/ops/gemm.cpp): `Cpu` big register tiles
// sized to the host's threads (lavapipe), `CpuFetchCalls` the same with 16-row tiles of 16
// invocations for wide problems whose rows are broadcast within subgroups (lavapipe from Mesa
// 25, whose texel fetches are function calls: docs/LAVAPIPE.md), `Gpu` 64x128 workgroup tiles of
// 128 invocations.
enum class GemmTileRule { Cpu, CpuFetchCalls, Gpu };

// Window attention (engine/ops/window_attention.cpp): one invocation per query, or one per window
// row of queries sharing each key/value fetch.
enum class AttentionQueries { One, WindowRow };

// The problem a window-attention variant is chosen for: a token grid h x w of `channels`, split
// into `heads`, attended in window x window windows.
struct AttentionShape {
  int64_t h = 0, w = 0, channels = 0, heads = 1, window = 7;
  auto operator<=>(const AttentionShape&) const = default;
};

// The problem Winograd or direct is chosen for: a stride-1, pad-1 3x3 convolution of an h x w
// image of cin channels to cout.
struct Conv3x3Shape {
  int64_t h = 0, w = 0, cin = 0, cout = 0;
  auto operator<=>(const Conv3x3Shape&) const = default;
};

struct GemmKernel;        // engine/ops/gemm_kernel.h
struct AttentionProblem;  // engine/ops/window_attention.h
struct Conv3x3Problem;    // engine/ops/winograd.h

// Where ops note the tunable problems they record, when set (the tuner's collection pass,
// engine/tuning.h): the first problem of each shape, without its buffers.
struct ProblemLog {
  std::map<GemmShape, GemmKernel>* gemm = nullptr;
  std::map<AttentionShape, AttentionProblem>* attention = nullptr;
  std::map<Conv3x3Shape, Conv3x3Problem>* conv3x3 = nullptr;  // the ones a build asks Winograd for
};

struct KernelPreferences {
  std::string device_class;  // "lavapipe", "lavapipe-mesa25", "rpi5", "gpu", ...
  GemmTileRule gemm_tile_rule = GemmTileRule::Gpu;
  ReadPath read_path = ReadPath::Texel;
  AttentionQueries attention_queries = AttentionQueries::One;
  bool winograd_3x3 = true;    // UPerHead's 3x3 convolutions by Winograd, where memory allows
  bool fp16_storage = true;    // precision auto tries fp16 storage first (on 16-bit storage devices)
  std::map<GemmShape, GemmTiling> gemm_tiles;     // per-shape tiles that replace the rule
  std::map<GemmShape, ReadPath> gemm_read_paths;  // per-shape GEMM reads that replace read_path
  std::map<AttentionShape, AttentionQueries> attention_variants;  // replace attention_queries
  // Per-shape Winograd (true) or direct (false) for the 3x3 convolutions a build runs as Winograd
  // (winograd_3x3 and the memory budget choose that per build, src/pipeline/build_policy.h).
  std::map<Conv3x3Shape, bool> conv3x3_winograd;
  ProblemLog problem_log;

  std::string summary() const;  // one line for `vkpose info`
  size_t per_shape_choices() const {
    return gemm_tiles.size() + gemm_read_paths.size() + attention_variants.size() + conv3x3_winograd.size();
  }
};

// The record of a device class: "lavapipe" (Mesa before 25), "lavapipe-mesa25", "gpu" (the
// default for GPUs) or a device profile's
// name (engine/device_caps.h's kernel_preferences_for picks the class of a device).
const KernelPreferences& kernel_preferences_of_class(const std::string& device_class);

}  // namespace vkpose
