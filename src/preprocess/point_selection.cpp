#include "src/preprocess/point_selection.h"

#include <fstream>
#include <iterator>

#include "core/error.h"
#include "core/input_file.h"

namespace vkpose {

NumpyRandomState::NumpyRandomState(uint32_t seed) {  // mt19937_seed (init_genrand)
  mt_[0] = seed;
  for (uint32_t i = 1; i < 624; ++i) mt_[i] = 1812433253u * (mt_[i - 1] ^ (mt_[i - 1] >> 30)) + i;
}

uint32_t NumpyRandomState::next_uint32() {
  if (pos_ == 624) {
    for (int i = 0; i < 624; ++i) {
      const uint32_t y = (mt_[i] & 0x80000000u) | (mt_[(i + 1) % 624] & 0x7fffffffu);
      mt_[i] = mt_[(i + 397) % 624] ^ (y >> 1) ^ ((y & 1u) ? 0x9908b0dfu : 0u);
    }
    pos_ = 0;
  }
  uint32_t y = mt_[pos_++];
  y ^= y >> 11;
  y ^= (y << 7) & 0x9d2c5680u;
  y ^= (y << 15) & 0xefc60000u;
  return y ^ (y >> 18);
}

uint64_t NumpyRandomState::interval(uint64_t max) {
  if (max == 0) return 0;
  uint64_t mask = max;
  for (int s = 1; s <= 32; s *= 2) mask |= mask >> s;
  if (max > 0xffffffffull) throw Error("NumpyRandomState::interval: ranges over 32 bits are not implemented");
  uint64_t v;
  while ((v = next_uint32() & mask) > max) {
  }
  return v;
}

std::vector<int32_t> select_points(const std::vector<float>& filled_depth, int n, uint32_t seed, int min_valid) {
  if (n <= 0) throw Error("select_points: n_points must be positive, got " + std::to_string(n));
  std::vector<int32_t> valid;
  for (size_t i = 0; i < filled_depth.size(); ++i)
    if (filled_depth[i] > 1e-6f) valid.push_back(int32_t(i));
  if (int64_t(valid.size()) < min_valid)
    throw Error("select_points: only " + std::to_string(valid.size()) + " valid depth pixels, the minimum is " +
                std::to_string(min_valid) + " (frame rejected)");
  NumpyRandomState rng(seed);
  std::vector<int32_t> chosen;
  chosen.reserve(size_t(n));
  if (valid.size() > size_t(n)) {
    std::vector<int64_t> mask(valid.size(), 0);  // numpy int array: the element type does not matter
    std::fill(mask.begin(), mask.begin() + n, 1);
    rng.shuffle(mask);
    for (size_t i = 0; i < valid.size(); ++i)
      if (mask[i]) chosen.push_back(valid[i]);
  } else {
    for (int i = 0; i < n; ++i) chosen.push_back(valid[size_t(i) % valid.size()]);  // np.pad 'wrap'
  }
  std::vector<int64_t> order(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) order[size_t(i)] = i;
  rng.shuffle(order);
  std::vector<int32_t> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) out[size_t(i)] = chosen[size_t(order[size_t(i)])];
  return out;
}

std::vector<int32_t> read_choose_file(const std::string& path, int n, int64_t pixels) {
  require_regular_file(path, "choose file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open the choose file");
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (bytes.size() != size_t(n) * 4)
    throw Error(path + ": " + std::to_string(bytes.size()) + " bytes, expected " + std::to_string(n) +
                " int32 pixel indices");
  std::vector<int32_t> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto* b = reinterpret_cast<const uint8_t*>(bytes.data()) + 4 * i;
    out[size_t(i)] = int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24);
    if (out[size_t(i)] < 0 || out[size_t(i)] >= pixels)
      throw Error(path + ": index " + std::to_string(i) + " is " + std::to_string(out[size_t(i)]) +
                  ", outside the image's " + std::to_string(pixels) + " pixels");
  }
  return out;
}

}  // namespace vkpose
