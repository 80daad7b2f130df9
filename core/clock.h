// Wall-clock milliseconds since a point in time: what every stage timing, start-up trace and
// benchmark of vkpose reports.
#pragma once
#include <chrono>

namespace vkpose {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

}  // namespace vkpose
