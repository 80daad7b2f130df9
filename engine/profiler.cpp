#include "engine/profiler.h"

#include <algorithm>
#include <cstdio>
#include <map>

namespace vkpose {
namespace {
std::vector<ProfileRow> group(const std::vector<DispatchTiming>& d, bool scope) {
  std::map<std::string, ProfileRow> rows;
  for (const auto& t : d) {
    const std::string& key = scope ? (t.scope.empty() ? std::string("(none)") : t.scope) : t.name;
    ProfileRow& r = rows[key];
    r.key = key;
    r.calls++;
    r.ms += t.ms;
    r.flops += t.flops;
  }
  std::vector<ProfileRow> out;
  for (auto& [k, r] : rows) out.push_back(r);
  std::sort(out.begin(), out.end(), [](const ProfileRow& a, const ProfileRow& b) { return a.ms > b.ms; });
  return out;
}
}  // namespace

double Profile::total_ms() const {
  double t = 0;
  for (const auto& d : dispatches) t += d.ms;
  return t;
}

std::vector<ProfileRow> Profile::by_name() const { return group(dispatches, false); }
std::vector<ProfileRow> Profile::by_scope() const { return group(dispatches, true); }

std::string Profile::table(bool group_by_scope) const {
  const double total = total_ms();
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-32s %6s %10s %7s %9s\n", group_by_scope ? "stage" : "op", "calls", "ms", "share",
                "GFLOP/s");
  out += line;
  for (const ProfileRow& r : group_by_scope ? by_scope() : by_name()) {
    double share = total > 0 ? 100.0 * r.ms / total : 0;
    if (r.flops > 0 && r.ms > 0)
      std::snprintf(line, sizeof line, "%-32s %6d %10.3f %6.1f%% %9.2f\n", r.key.c_str(), r.calls, r.ms, share,
                    r.flops / (r.ms * 1e6));
    else
      std::snprintf(line, sizeof line, "%-32s %6d %10.3f %6.1f%% %9s\n", r.key.c_str(), r.calls, r.ms, share, "-");
    out += line;
  }
  std::snprintf(line, sizeof line, "%-32s %6zu %10.3f\n", "total", dispatches.size(), total);
  out += line;
  return out;
}

}  // namespace vkpose
