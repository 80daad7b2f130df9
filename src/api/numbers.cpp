// vkpose::io's number parsing: the internal strict parser (models/format/numbers.h), for callers
// of the public headers.
#include <vkpose/io.h>

#include "models/format/numbers.h"

namespace vkpose::io {

bool parse_decimal(const std::string& text, double* out) { return vkpose::parse_decimal(text, out); }
bool parse_integer(const std::string& text, int64_t min, int64_t max, int64_t* out) {
  return vkpose::parse_integer(text, min, max, out);
}

}  // namespace vkpose::io
