// Tensor descriptions: element type and shape. Row-major, last dimension contiguous; feature
// maps are channels-last ([H, W, C]) so that a 1x1 convolution is a plain GEMM.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose {

enum class DType : uint8_t { F32, F16, I32, U32, U16, U8 };

size_t dtype_size(DType t);
const char* dtype_name(DType t);
// F32 or F16: the dtypes float kernels read and write (fp16 storage, fp32 arithmetic).
inline bool is_float(DType t) { return t == DType::F32 || t == DType::F16; }

using Shape = std::vector<int64_t>;

int64_t numel(const Shape& s);
std::string shape_str(const Shape& s);

struct TensorDesc {
  DType dtype = DType::F32;
  Shape shape;
  int64_t numel() const { return vkpose::numel(shape); }
  uint64_t bytes() const { return uint64_t(numel()) * dtype_size(dtype); }
  int64_t dim(int i) const { return shape.at(i < 0 ? shape.size() + i : i); }
  size_t rank() const { return shape.size(); }
  std::string str() const;  // e.g. "f32[97,131]"
  bool operator==(const TensorDesc& o) const { return dtype == o.dtype && shape == o.shape; }
};

}  // namespace vkpose
