#include "core/numbers.h"

#include <charconv>
#include <cmath>
#include <sstream>

namespace vkpose {

bool parse_decimal(std::string_view s, double* out) {
  // from_chars(general) reads decimal only (no "0x"); it still reads "inf"/"nan", refused below.
  if (s.empty() || !(s[0] == '-' || (s[0] >= '0' && s[0] <= '9'))) return false;
  if (s[0] == '-' && (s.size() < 2 || s[1] < '0' || s[1] > '9')) return false;
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool parse_integer(std::string_view s, int64_t min, int64_t max, int64_t* out) {
  if (s.empty() || !(s[0] == '-' || (s[0] >= '0' && s[0] <= '9'))) return false;
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (ec != std::errc() || end != s.data() + s.size() || v < min || v > max) return false;
  *out = v;
  return true;
}

std::string format_number(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

}  // namespace vkpose
