// IEEE 754 binary16 <-> binary32 on the host, as the GPU converts (OpFConvert: round to nearest
// even, overflow to infinity, subnormals kept).
#pragma once
#include <cstdint>
#include <vector>

namespace vkpose {

float half_to_float(uint16_t h);
uint16_t float_to_half(float f);
std::vector<uint16_t> to_half(const std::vector<float>& v);
std::vector<float> from_half(const std::vector<uint16_t>& v);

}  // namespace vkpose
