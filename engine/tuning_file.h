// The tuning file: per-shape kernel choices measured by `vkpose tune` (engine/tuning.h), keyed by
// the device, driver and shader build they were measured on. JSON, several devices per file:
//   {"vkpose_tuning": 1, "devices": [{"device": ..., "vendor_id": ..., "device_id": ...,
//     "driver": "Mesa 22.3.6", "vector_width": 512, "shaders": "<hash>", "profile": "", "precision": "fp32",
//     "gemm": [{"M": .., "N": .., "K": .., "taps": .., "batch": .., "tile": [TM, TN4, XC, LOCAL, UNROLL],
//               "reads": "texel"|"storage"}, ...],
//     "attention": [{"h": .., "w": .., "channels": .., "heads": .., "window": .., "queries": "one"|"window_row"}, ...],
//     "conv3x3": [{"h": .., "w": .., "cin": .., "cout": .., "winograd": true|false}, ...]}]}
// Reading and writing it needs no device (the fuzz target tests/fuzz/fuzz_tuning_file.cpp feeds
// parse_tuning).
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "engine/kernel_preferences.h"

namespace vkpose {

// What a tuning was measured on; a tuning applies only where every field matches.
struct TuningKey {
  std::string device;             // the device's name
  uint32_t vendor_id = 0, device_id = 0;
  std::string driver;             // DeviceCaps::driver_version_string
  int vector_width = 0;           // lavapipe's effective LP_NATIVE_VECTOR_WIDTH (0: not lavapipe)
  std::string shaders;            // hash of the embedded SPIR-V (engine/shader_build.h)
  // The device profile emulated (DeviceCaps::profile, "" for none): a profile has kernel rules
  // and limits of its own, so the real device's tuning does not hold under it.
  std::string profile;
  // The storage precision the caller built for (its own name for it, e.g. "fp32"): the shapes'
  // best kernels differ between fp32 and fp16 operands.
  std::string precision;
  auto operator<=>(const TuningKey&) const = default;
  std::string str() const;        // for messages
};

// The per-shape choices of one device (KernelPreferences' override maps): only the shapes whose
// measured best differs from the kernel rules', so the rules' own choices follow the rules of the
// build that reads the file.
struct TunedChoices {
  std::map<GemmShape, GemmTiling> gemm_tiles;
  std::map<GemmShape, ReadPath> gemm_read_paths;
  std::map<AttentionShape, AttentionQueries> attention_variants;
  std::map<Conv3x3Shape, bool> conv3x3_winograd;
  size_t size() const;  // shapes with a choice (a GEMM's tile and read path count once)
  bool operator==(const TunedChoices&) const = default;
  void apply_to(KernelPreferences& k) const;  // adds (replaces) these choices
};

struct TuningEntry {
  TuningKey key;
  TunedChoices choices;
};

// Throws vkpose::Error naming `source` on anything that is not a well-formed tuning file:
// syntax, missing or mistyped fields, values out of range, a device listed twice.
std::vector<TuningEntry> parse_tuning(const std::string& text, const std::string& source);
std::string tuning_json(const std::vector<TuningEntry>& entries);

// $VKPOSE_TUNING_FILE when set (a tuning kept elsewhere, or a path with no file to run on the
// rules: CTest sets one), else $XDG_CACHE_HOME/vkpose/tuning.json, else
// ~/.cache/vkpose/tuning.json (beside the pipeline cache); "" without any of the variables.
std::string default_tuning_path();

struct LoadedTuning {
  enum class Status { Absent, Used, Stale, Corrupt };
  Status status = Status::Absent;
  std::string path;
  std::string warning;  // one line, for Stale and Corrupt
  TunedChoices choices; // Used only
};

// The entry for `key` in the file at `path`. No file: Absent. A file without an entry for the key:
// Stale; one that cannot be read or parsed: Corrupt. Never throws for the file's content.
LoadedTuning load_tuning(const std::string& path, const TuningKey& key);

// Puts `entry` into the file at `path` in place of the entry with its key, keeping the other
// devices' entries (a corrupt file is replaced). Written to a temporary file then renamed over
// `path`, so concurrent readers only ever see a whole file; writers hold a lock on the file's
// folder (flock) from their read to the rename, so concurrent writers keep each other's entries.
void save_tuning(const std::string& path, const TuningEntry& entry);

}  // namespace vkpose
