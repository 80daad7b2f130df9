// The official choice of the N sampled pixels (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item: c_mask, np.random.shuffle), replayed exactly: numpy's legacy
// RandomState(seed) (MT19937 + its `shuffle`) is reimplemented, so a seed gives the same pixels
// as the Python reference and the golden data (`pre.choose`).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

// numpy.random.RandomState(seed), only the part the loader uses.
class NumpyRandomState {
 public:
  explicit NumpyRandomState(uint32_t seed);
  uint32_t next_uint32();
  uint64_t interval(uint64_t max);  // numpy's random_interval: uniform in [0, max], rejection sampling
  template <class T>
  void shuffle(std::vector<T>& v) {  // RandomState.shuffle of a 1-D array (Fisher-Yates from the end)
    for (size_t i = v.size(); i-- > 1;) std::swap(v[i], v[size_t(interval(i))]);
  }

 private:
  uint32_t mt_[624];
  int pos_ = 624;
};

// valid = filled_depth > 1e-6 (on the filled depth, raw units). With more than n valid pixels a
// uniformly random subset of n (a shuffled 0/1 mask, ascending), otherwise the valid pixels
// wrap-padded to n (duplicates); then the order is shuffled. Returns n row-major pixel indices
// (row * W + col). Throws an Error naming the count when fewer than `min_valid` pixels are valid
// (the official loader rejects such frames).
std::vector<int32_t> select_points(const std::vector<float>& filled_depth, int n, uint32_t seed, int min_valid = 400);

// The indices of a choose.bin (n int32 little-endian), each checked to lie in [0, pixels).
std::vector<int32_t> read_choose_file(const std::string& path, int n, int64_t pixels);

}  // namespace vkpose
