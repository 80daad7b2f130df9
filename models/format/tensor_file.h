// Reader of safetensors-compatible files: vkpose weights (.vkpw) and golden dumps. The file is
// memory-mapped and validated as a whole before anything uses it: header length, header JSON,
// every tensor's dtype, shape and byte range (64-byte aligned, tiling the data section in offset
// order with zero padding, as weights_converter/README.md specifies). Every error names
// the file and, where there is one, the tensor.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/tensor.h"

namespace vkpose {

enum class FileDType { F64, F32, F16, I64, I32, I16, I8, U64, U32, U16, U8, BOOL };
const char* file_dtype_name(FileDType t);
size_t file_dtype_size(FileDType t);

struct FileTensor {
  std::string name;
  FileDType dtype = FileDType::F32;
  Shape shape;
  const uint8_t* data = nullptr;
  size_t bytes = 0;
  std::string file;  // for errors

  int64_t numel() const { return vkpose::numel(shape); }
  std::string describe() const;  // "F32[96,3,4,4]"
  std::vector<float> to_f32() const;    // any float or integer dtype, converted
  void write_f32(float* dst) const;     // the same into numel() floats at `dst`
  void write_f16(uint16_t* dst) const;  // as binary16 (an F16 tensor copied, others rounded)
  std::vector<int32_t> to_i32() const;  // integer dtypes; range-checked
  // Throws naming the tensor unless dtype and shape are exactly these.
  void expect(FileDType dtype, const Shape& shape) const;
  void expect_shape(const Shape& shape) const;
};

class TensorFile {
 public:
  static std::shared_ptr<const TensorFile> open(const std::string& path);
  ~TensorFile();

  const std::string& path() const { return path_; }
  bool has(const std::string& name) const { return index_.count(name) > 0; }
  const FileTensor& get(const std::string& name) const;  // throws naming the file and the tensor
  const std::vector<FileTensor>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  const std::string& metadata(const std::string& key) const;  // throws when absent
  // Throws naming the first float tensor holding a NaN or an infinity.
  void check_finite() const;
  // Throws unless metadata vkpose.data_sha256 is present and equals the SHA-256 of the data
  // section (every byte after the header).
  void verify_data_checksum() const;
  // Drops the file's pages from this process's resident memory once their tensors are on the
  // device; a later read maps them from the file again (the data does not change).
  void release_pages() const;

 private:
  TensorFile() = default;
  std::string path_;
  void* map_ = nullptr;
  size_t map_bytes_ = 0;
  const uint8_t* blob_ = nullptr;  // the data section
  size_t blob_bytes_ = 0;
  std::vector<FileTensor> tensors_;
  std::map<std::string, size_t> index_;
  std::map<std::string, std::string> metadata_;
};

// A tensor to write: raw little-endian bytes of `dtype` in `shape`.
struct TensorBlob {
  std::string name;
  FileDType dtype = FileDType::F32;
  Shape shape;
  std::vector<uint8_t> bytes;
  static TensorBlob f32(std::string name, Shape shape, const std::vector<float>& v);
  static TensorBlob i32(std::string name, Shape shape, const std::vector<int32_t>& v);
  static TensorBlob u8(std::string name, Shape shape, const std::vector<uint8_t>& v);
};

// Writes a safetensors-compatible file (64-byte aligned tensors, as weights_converter/vkpw.py
// does) through a temporary file, so a failure leaves nothing half-written. Throws naming the
// path or the tensor whose byte count does not match its shape.
void write_tensor_file(const std::string& path, const std::vector<TensorBlob>& tensors,
                       const std::map<std::string, std::string>& metadata = {});

}  // namespace vkpose
