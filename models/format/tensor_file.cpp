#include "models/format/tensor_file.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"
#include "engine/half.h"
#include "core/input_file.h"
#include "core/json.h"
#include "models/format/sha256.h"

namespace vkpose {
namespace {

struct DTypeInfo {
  FileDType type;
  const char* name;
  size_t size;
};
constexpr DTypeInfo kDTypes[] = {
    {FileDType::F64, "F64", 8}, {FileDType::F32, "F32", 4}, {FileDType::F16, "F16", 2}, {FileDType::I64, "I64", 8},
    {FileDType::I32, "I32", 4}, {FileDType::I16, "I16", 2}, {FileDType::I8, "I8", 1},   {FileDType::U64, "U64", 8},
    {FileDType::U32, "U32", 4}, {FileDType::U16, "U16", 2}, {FileDType::U8, "U8", 1},   {FileDType::BOOL, "BOOL", 1},
};
constexpr uint64_t kMaxHeader = 100u << 20;
constexpr uint64_t kAlign = 64;  // weights_converter/README.md

template <class T>
T load(const uint8_t* p, int64_t i) {
  T v;
  std::memcpy(&v, p + i * int64_t(sizeof(T)), sizeof(T));
  return v;
}

}  // namespace

const char* file_dtype_name(FileDType t) {
  for (const auto& d : kDTypes)
    if (d.type == t) return d.name;
  return "?";
}

size_t file_dtype_size(FileDType t) {
  for (const auto& d : kDTypes)
    if (d.type == t) return d.size;
  return 0;
}

std::string FileTensor::describe() const { return std::string(file_dtype_name(dtype)) + shape_str(shape); }

namespace {
template <class T, class Convert>
void convert_all(const uint8_t* data, int64_t n, float* dst, Convert convert) {
  for (int64_t i = 0; i < n; ++i) dst[i] = convert(load<T>(data, i));
}
}  // namespace

void FileTensor::write_f32(float* dst) const {
  const int64_t n = numel();
  auto cast = [](auto v) { return float(v); };
  switch (dtype) {
    case FileDType::F32: std::memcpy(dst, data, size_t(n) * 4); break;
    case FileDType::F64: convert_all<double>(data, n, dst, cast); break;
    case FileDType::F16: convert_all<uint16_t>(data, n, dst, half_to_float); break;
    case FileDType::I64: convert_all<int64_t>(data, n, dst, cast); break;
    case FileDType::I32: convert_all<int32_t>(data, n, dst, cast); break;
    case FileDType::I16: convert_all<int16_t>(data, n, dst, cast); break;
    case FileDType::I8: convert_all<int8_t>(data, n, dst, cast); break;
    case FileDType::U64: convert_all<uint64_t>(data, n, dst, cast); break;
    case FileDType::U32: convert_all<uint32_t>(data, n, dst, cast); break;
    case FileDType::U16: convert_all<uint16_t>(data, n, dst, cast); break;
    case FileDType::U8: case FileDType::BOOL: convert_all<uint8_t>(data, n, dst, cast); break;
  }
}

std::vector<float> FileTensor::to_f32() const {
  std::vector<float> out(static_cast<size_t>(numel()));
  write_f32(out.data());
  return out;
}

void FileTensor::write_f16(uint16_t* dst) const {
  const int64_t n = numel();
  if (dtype == FileDType::F16) {
    std::memcpy(dst, data, size_t(n) * 2);
    return;
  }
  const std::vector<float> f = to_f32();
  for (int64_t i = 0; i < n; ++i) dst[i] = float_to_half(f[size_t(i)]);
}

std::vector<int32_t> FileTensor::to_i32() const {
  const int64_t n = numel();
  std::vector<int32_t> out(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    int64_t v;
    switch (dtype) {
      case FileDType::I64: v = load<int64_t>(data, i); break;
      case FileDType::I32: v = load<int32_t>(data, i); break;
      case FileDType::I16: v = load<int16_t>(data, i); break;
      case FileDType::I8: v = load<int8_t>(data, i); break;
      case FileDType::U32: v = load<uint32_t>(data, i); break;
      case FileDType::U16: v = load<uint16_t>(data, i); break;
      case FileDType::U8: case FileDType::BOOL: v = data[i]; break;
      default: throw InputError(file + ": tensor '" + name + "' is " + describe() + ", not an integer tensor");
    }
    if (v < INT32_MIN || v > INT32_MAX) throw InputError(file + ": tensor '" + name + "' has a value outside int32");
    out[i] = int32_t(v);
  }
  return out;
}

void FileTensor::expect(FileDType want, const Shape& want_shape) const {
  if (dtype != want || shape != want_shape)
    throw InputError(file + ": tensor '" + name + "' is " + describe() + ", expected " + file_dtype_name(want) +
                shape_str(want_shape));
}

void FileTensor::expect_shape(const Shape& want_shape) const {
  if (shape != want_shape)
    throw InputError(file + ": tensor '" + name + "' has shape " + shape_str(shape) + ", expected " + shape_str(want_shape));
}

std::shared_ptr<const TensorFile> TensorFile::open(const std::string& path) {
  std::shared_ptr<TensorFile> f(new TensorFile);
  f->path_ = path;
  require_regular_file(path, "weights/tensor file");
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw InputError(path + ": cannot open file (" + std::strerror(errno) + ")");
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(path + ": not a regular file");
  }
  f->map_bytes_ = size_t(st.st_size);
  if (f->map_bytes_ < 8) {
    ::close(fd);
    throw InputError(path + ": truncated file (" + std::to_string(f->map_bytes_) + " bytes; not a weights/tensor file)");
  }
  f->map_ = mmap(nullptr, f->map_bytes_, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (f->map_ == MAP_FAILED) {
    f->map_ = nullptr;
    throw InputError(path + ": cannot map file");
  }
  const uint8_t* base = static_cast<const uint8_t*>(f->map_);
  uint64_t header_len;
  std::memcpy(&header_len, base, 8);
  if (header_len > kMaxHeader || 8 + header_len > f->map_bytes_)
    throw InputError(path + ": header length " + std::to_string(header_len) + " does not fit the " +
                std::to_string(f->map_bytes_) + "-byte file (truncated or not a safetensors/.vkpw file)");
  if ((8 + header_len) % kAlign)
    throw InputError(path + ": header of " + std::to_string(header_len) + " bytes is not padded to a 64-byte boundary (8 + length)");
  const std::string header(reinterpret_cast<const char*>(base + 8), size_t(header_len));
  Json j = Json::parse(header, path + " header");
  if (!j.is_object()) throw InputError(path + ": header is not a JSON object");
  const uint8_t* blob = base + 8 + header_len;
  const uint64_t blob_bytes = f->map_bytes_ - 8 - header_len;
  for (const auto& [name, entry] : j.object()) {
    if (name == "__metadata__") {
      for (const auto& [k, v] : entry.object(path + ": __metadata__")) f->metadata_[k] = v.string(path + ": metadata '" + k + "'");
      continue;
    }
    const std::string what = path + ": tensor '" + name + "'";
    FileTensor t;
    t.name = name;
    t.file = path;
    const std::string& dt = entry.at("dtype", what).string(what + " dtype");
    auto d = std::find_if(std::begin(kDTypes), std::end(kDTypes), [&](const DTypeInfo& i) { return dt == i.name; });
    if (d == std::end(kDTypes)) throw InputError(what + ": unknown dtype '" + dt + "'");
    t.dtype = d->type;
    uint64_t count = 1;
    for (const Json& s : entry.at("shape", what).array(what + " shape")) {
      int64_t v = s.integer(what + " shape");
      if (v < 0) throw InputError(what + ": negative dimension");
      if (__builtin_mul_overflow(count, uint64_t(v), &count) || count > (uint64_t(1) << 48))
        throw InputError(what + ": shape has more elements than any file can hold");
      t.shape.push_back(v);
    }
    const Json& offs = entry.at("data_offsets", what);
    if (offs.size() != 2) throw InputError(what + ": data_offsets must be [begin, end]");
    const int64_t b = offs[0].integer(what + " data_offsets"), e = offs[1].integer(what + " data_offsets");
    if (b < 0 || e < b || uint64_t(e) > blob_bytes)
      throw InputError(what + ": byte range [" + std::to_string(b) + ", " + std::to_string(e) + ") lies outside the " +
                  std::to_string(blob_bytes) + "-byte data section (truncated file?)");
    const uint64_t want = count * d->size;  // count <= 2^48, so this cannot overflow
    if (uint64_t(e - b) != want)
      throw InputError(what + ": " + t.describe() + " needs " + std::to_string(want) + " bytes, its range holds " +
                  std::to_string(e - b));
    if (b % kAlign) throw InputError(what + ": data offset " + std::to_string(b) + " is not 64-byte aligned");
    t.data = blob + b;
    t.bytes = size_t(e - b);
    f->tensors_.push_back(std::move(t));
  }
  // In offset order the tensors tile the data section: each starts at the first 64-byte
  // boundary after the previous one, the padding is zero, and the last one ends the file.
  std::vector<size_t> order(f->tensors_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const FileTensor &p = f->tensors_[a], &q = f->tensors_[b];
    return p.data != q.data ? p.data < q.data : p.bytes < q.bytes;
  });
  const FileTensor* previous = nullptr;
  uint64_t end = 0;  // where the previous tensor ends, relative to the data section
  for (size_t i : order) {
    const FileTensor& q = f->tensors_[i];
    const uint64_t begin = uint64_t(q.data - blob), aligned = (end + kAlign - 1) / kAlign * kAlign;
    if (begin < end) throw InputError(path + ": tensors '" + previous->name + "' and '" + q.name + "' overlap");
    if (begin != aligned)
      throw InputError(path + ": " + std::to_string(begin - end) + " bytes between tensor '" + (previous ? previous->name : "") +
                  "' and tensor '" + q.name + "' (padding must end at the next 64-byte boundary)");
    for (uint64_t p = end; p < begin; ++p)
      if (blob[p]) throw InputError(path + ": non-zero padding before tensor '" + q.name + "'");
    end = begin + q.bytes;
    previous = &q;
  }
  if (end != blob_bytes)
    throw InputError(path + ": " + std::to_string(blob_bytes - end) + " bytes after the last tensor (data section of " +
                std::to_string(blob_bytes) + " bytes)");
  f->blob_ = blob;
  f->blob_bytes_ = size_t(blob_bytes);
  for (size_t i = 0; i < f->tensors_.size(); ++i) f->index_[f->tensors_[i].name] = i;
  return f;
}

TensorFile::~TensorFile() {
  if (map_) munmap(map_, map_bytes_);
}

void TensorFile::release_pages() const {
  if (map_) madvise(map_, map_bytes_, MADV_DONTNEED);
}

const FileTensor& TensorFile::get(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) throw InputError(path_ + ": no tensor named '" + name + "'");
  return tensors_[it->second];
}

const std::string& TensorFile::metadata(const std::string& key) const {
  auto it = metadata_.find(key);
  if (it == metadata_.end()) throw InputError(path_ + ": metadata has no '" + key + "' (not a vkpose file?)");
  return it->second;
}

void TensorFile::verify_data_checksum() const {
  auto it = metadata_.find("vkpose.data_sha256");
  if (it == metadata_.end())
    throw InputError(path_ + ": no data checksum recorded (metadata vkpose.data_sha256; convert.py records it), nothing to verify");
  const std::string actual = sha256_hex(blob_, blob_bytes_);
  if (actual != it->second)
    throw InputError(path_ + ": data checksum mismatch: recorded " + it->second + ", the data hashes to " + actual + " (corrupt file)");
}

namespace {
// The index of the first element whose exponent bits are all ones (NaN or infinity), or n. The
// scan without an early exit (bits OR-ed per block) is what the compiler vectorises: a clean
// 150 MB file is read in tens of milliseconds.
template <class Bits>
int64_t first_non_finite(const uint8_t* data, int64_t n, Bits exponent) {
  constexpr int64_t kBlock = 4096;
  for (int64_t b = 0; b < n; b += kBlock) {
    const int64_t e = std::min(n, b + kBlock);
    Bits bad = 0;
    for (int64_t i = b; i < e; ++i) bad |= Bits((load<Bits>(data, i) & exponent) == exponent);
    if (bad)
      for (int64_t i = b; i < e; ++i)
        if ((load<Bits>(data, i) & exponent) == exponent) return i;
  }
  return n;
}
}  // namespace

void TensorFile::check_finite() const {
  for (const FileTensor& t : tensors_) {
    int64_t at = t.numel();
    if (t.dtype == FileDType::F32) at = first_non_finite<uint32_t>(t.data, t.numel(), 0x7f800000u);
    else if (t.dtype == FileDType::F16) at = first_non_finite<uint16_t>(t.data, t.numel(), 0x7c00u);
    else if (t.dtype == FileDType::F64) {  // as floats: a double beyond float's range is an infinity here
      const std::vector<float> v = t.to_f32();
      at = std::find_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); }) - v.begin();
    }
    if (at == t.numel()) continue;
    const float v = t.to_f32()[size_t(at)];
    throw InputError(path_ + ": tensor '" + t.name + "' holds " + (std::isnan(v) ? "NaN" : "Inf") + " at element " +
                     std::to_string(at));
  }
}

namespace {
template <class T>
TensorBlob blob(std::string name, FileDType dtype, Shape shape, const std::vector<T>& v) {
  TensorBlob b{std::move(name), dtype, std::move(shape), std::vector<uint8_t>(v.size() * sizeof(T))};
  std::memcpy(b.bytes.data(), v.data(), b.bytes.size());
  return b;
}
}  // namespace

TensorBlob TensorBlob::f32(std::string name, Shape shape, const std::vector<float>& v) {
  return blob(std::move(name), FileDType::F32, std::move(shape), v);
}
TensorBlob TensorBlob::i32(std::string name, Shape shape, const std::vector<int32_t>& v) {
  return blob(std::move(name), FileDType::I32, std::move(shape), v);
}
TensorBlob TensorBlob::u8(std::string name, Shape shape, const std::vector<uint8_t>& v) {
  return blob(std::move(name), FileDType::U8, std::move(shape), v);
}

void write_tensor_file(const std::string& path, const std::vector<TensorBlob>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  std::string header = "{";
  if (!metadata.empty()) {
    header += "\"__metadata__\":{";
    bool first = true;
    for (const auto& [k, v] : metadata) header += (first ? "" : ",") + json_quote(k) + ":" + json_quote(v), first = false;
    header += "}";
  }
  uint64_t offset = 0;
  for (const TensorBlob& t : tensors) {
    if (t.bytes.size() != uint64_t(numel(t.shape)) * file_dtype_size(t.dtype))
      throw InputError(path + ": tensor '" + t.name + "' has " + std::to_string(t.bytes.size()) + " bytes for " +
                  file_dtype_name(t.dtype) + shape_str(t.shape));
    offset = (offset + 63) / 64 * 64;
    header += std::string(header.size() > 1 ? "," : "") + json_quote(t.name) + ":{\"dtype\":\"" + file_dtype_name(t.dtype) +
              "\",\"shape\":[";
    for (size_t i = 0; i < t.shape.size(); ++i) header += (i ? "," : "") + std::to_string(t.shape[i]);
    header += "],\"data_offsets\":[" + std::to_string(offset) + "," + std::to_string(offset + t.bytes.size()) + "]}";
    offset += t.bytes.size();
  }
  header += "}";
  while ((8 + header.size()) % 64) header += ' ';
  const std::string tmp = path + ".partial";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw InputError(path + ": cannot write");
    const uint64_t n = header.size();
    f.write(reinterpret_cast<const char*>(&n), 8);
    f.write(header.data(), std::streamsize(header.size()));
    uint64_t at = 0;
    const std::string zeros(64, '\0');
    for (const TensorBlob& t : tensors) {
      const uint64_t aligned = (at + 63) / 64 * 64;
      f.write(zeros.data(), std::streamsize(aligned - at));
      f.write(reinterpret_cast<const char*>(t.bytes.data()), std::streamsize(t.bytes.size()));
      at = aligned + t.bytes.size();
    }
    f.close();  // the last buffered bytes are written here: a full disk shows now
    if (!f) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write (rename failed)");
  }
}

}  // namespace vkpose
