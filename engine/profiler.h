// GPU timestamps per dispatch, aggregated per op name (and per scope) into a printable table.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

struct DispatchTiming {
  std::string name;   // op kind, e.g. "gemm", "conv2d_3x3"
  std::string scope;  // model stage, e.g. "swin.stage1"; may be empty
  double flops = 0;   // useful floating-point operations (2 per multiply-add)
  double ms = 0;
};

struct ProfileRow {
  std::string key;
  int calls = 0;
  double ms = 0, flops = 0;
};

class Profile {
 public:
  std::vector<DispatchTiming> dispatches;
  double total_ms() const;
  // Rows sorted by time, grouped by op name or by scope.
  std::vector<ProfileRow> by_name() const;
  std::vector<ProfileRow> by_scope() const;
  // "op | calls | ms | share | GFLOP/s" table.
  std::string table(bool group_by_scope = false) const;
};

}  // namespace vkpose
