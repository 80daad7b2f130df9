// Strict parsing of numbers typed by a user or read from a text file: plain decimal notation
// only (optional '-', digits, optional fraction and exponent), the whole text consumed. Hex,
// "inf", "nan", a leading '+', blanks and trailing characters are rejected, and so is a value
// that overflows a double. Each function returns false instead of throwing, so the caller can
// name the file, option or field in its message.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

namespace vkpose {

// A finite double.
bool parse_decimal(std::string_view text, double* out);
// An integer in [min, max], decimal digits only (no fraction, no exponent).
bool parse_integer(std::string_view text, int64_t min, int64_t max, int64_t* out);

// A value as error messages quote it: 9 significant digits.
std::string format_number(double v);

}  // namespace vkpose
