// SHA-256 (FIPS 180-4) of a byte range, as lowercase hex: the data checksum of a .vkpw
// (metadata vkpose.data_sha256, written by weights_converter/conversion/convert.py; `vkpose info --verify`).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace vkpose {

std::string sha256_hex(const uint8_t* data, size_t size);

}  // namespace vkpose
