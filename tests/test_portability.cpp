// What the parsers must not take from the machine they run on (issue 28: arm64, where `char` is
// unsigned, besides amd64, where it is signed): bytes >= 0x80 in JSON strings, tensor names and
// 16-bit depth values read the same either way; the weights reader refuses a tensor at an
// unaligned offset (the format requires 64-byte alignment) and reads every dtype through memcpy;
// counts that exceed 32 bits keep 64 bits. CPU only; runs in the native and the arm64 build.
#include <gtest/gtest.h>

#include <climits>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>

#include <unistd.h>

#include "core/error.h"
#include "engine/tensor.h"
#include "core/json.h"
#include "core/numbers.h"
#include "models/format/tensor_file.h"
#include "src/io/depth_image.h"

namespace vkpose::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("vkpose_portability_" + std::to_string(::getpid()) + "_" + name);
}

// "é" (C3 A9), a lone 0x80, 0xFF: bytes that are negative as a signed char.
const std::string kHighBytes = "\xC3\xA9-\x80-\xFF";

TEST(Portability, ReportsTheTarget) {
  static_assert(sizeof(size_t) == 8 && sizeof(void*) == 8, "vkpose assumes a 64-bit (LP64) target");
  static_assert(sizeof(int64_t) == 8 && sizeof(long long) == 8);
  static_assert(CHAR_BIT == 8);
  RecordProperty("char_is_signed", std::is_signed_v<char> ? "yes" : "no");
#if defined(__aarch64__)
  EXPECT_FALSE(std::is_signed_v<char>);  // AAPCS64: plain char is unsigned
#elif defined(__x86_64__)
  EXPECT_TRUE(std::is_signed_v<char>);
#endif
}

TEST(Portability, JsonHighBytesParseTheSame) {
  const Json j = Json::parse("{\"" + kHighBytes + "\": \"" + kHighBytes + "\", \"u\": \"\\u00e9\\u20ac\"}", "test");
  ASSERT_TRUE(j.has(kHighBytes));
  EXPECT_EQ(j.at(kHighBytes).string(), kHighBytes);
  EXPECT_EQ(j.at("u").string(), "\xC3\xA9\xE2\x82\xAC");  // \u escapes written as UTF-8 bytes
  // json_quote escapes control characters only: high bytes pass through, and the quoted text
  // parses back to the same bytes.
  const std::string quoted = json_quote(kHighBytes + "\x01");
  EXPECT_EQ(quoted, "\"" + kHighBytes + "\\u0001\"");
  EXPECT_EQ(Json::parse(quoted, "test").string(), kHighBytes + "\x01");
  // A high byte where a number belongs is an error, not a digit.
  EXPECT_THROW(Json::parse("[1\xB2]", "test"), Error);
  double v = 0;
  EXPECT_FALSE(parse_decimal("\xB2", &v));
  EXPECT_FALSE(parse_decimal("1\xB9", &v));
  int64_t i = 0;
  EXPECT_FALSE(parse_integer("\xB3", 0, 10, &i));
}

TEST(Portability, TensorNamesAndSignedDtypes) {
  const fs::path path = temp_path("names.safetensors");
  // I8 -1 and -128 stay negative, U8 255 stays 255 (the dtype decides, not char).
  TensorBlob i8{"int8 " + kHighBytes, FileDType::I8, {3}, {0xFF, 0x80, 0x7F}};
  TensorBlob u8 = TensorBlob::u8("u8", {2}, {255, 128});
  TensorBlob f32 = TensorBlob::f32("f32", {3}, {1.5f, -2.25f, 3e38f});
  write_tensor_file(path.string(), {u8, i8, f32}, {{"key " + kHighBytes, kHighBytes}});
  auto f = TensorFile::open(path.string());
  EXPECT_EQ(f->metadata("key " + kHighBytes), kHighBytes);
  const FileTensor& t = f->get("int8 " + kHighBytes);
  EXPECT_EQ(t.to_f32(), (std::vector<float>{-1.f, -128.f, 127.f}));
  EXPECT_EQ(t.to_i32(), (std::vector<int32_t>{-1, -128, 127}));
  EXPECT_EQ(f->get("u8").to_i32(), (std::vector<int32_t>{255, 128}));
  EXPECT_EQ(f->get("f32").to_f32(), (std::vector<float>{1.5f, -2.25f, 3e38f}));
  // Each tensor starts at a 64-byte boundary of the file (so of the page-aligned mapping).
  for (const FileTensor& x : f->tensors()) EXPECT_EQ(reinterpret_cast<uintptr_t>(x.data) % 64, 0u) << x.name;
  f.reset();
  fs::remove(path);
}

// A file whose only F32 tensor starts at data offset `offset` (header padded to 64 bytes).
void write_raw(const fs::path& path, int64_t offset) {
  std::string header = "{\"x\":{\"dtype\":\"F32\",\"shape\":[2],\"data_offsets\":[" + std::to_string(offset) + "," +
                       std::to_string(offset + 8) + "]}}";
  while ((8 + header.size()) % 64) header += ' ';
  const uint64_t n = header.size();
  std::ofstream o(path, std::ios::binary);
  o.write(reinterpret_cast<const char*>(&n), 8);
  o.write(header.data(), std::streamsize(n));
  const std::string zeros(size_t(offset), '\0');
  o.write(zeros.data(), std::streamsize(zeros.size()));
  const float v[2] = {1.f, 2.f};
  o.write(reinterpret_cast<const char*>(v), 8);
}

TEST(Portability, UnalignedTensorOffsetIsRefused) {
  const fs::path path = temp_path("unaligned.safetensors");
  write_raw(path, 0);
  EXPECT_EQ(TensorFile::open(path.string())->get("x").to_f32(), (std::vector<float>{1.f, 2.f}));
  write_raw(path, 4);  // a float at file offset 8 + header + 4: not allowed by the format
  try {
    TensorFile::open(path.string());
    ADD_FAILURE() << "an unaligned tensor was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("data offset 4 is not 64-byte aligned"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(Portability, SixtyFourBitCounts) {
  EXPECT_EQ(numel(Shape{65536, 65536, 3}), int64_t(3) << 32);
  EXPECT_EQ(Json::parse("[4294967297]", "test")[0].integer(), int64_t(4294967297));
  EXPECT_EQ(Json::parse("[-4294967297]", "test")[0].integer(), int64_t(-4294967297));
  int64_t i = 0;
  EXPECT_TRUE(parse_integer("4294967295", 0, 4294967295, &i));
  EXPECT_EQ(i, 4294967295);
  EXPECT_FALSE(parse_integer("4294967296", 0, 4294967295, &i));
}

TEST(Portability, DepthValuesAbove32767) {
  const fs::path path = temp_path("depth.png");
  DepthImage d;
  d.width = 3, d.height = 1, d.data = {0x8000, 0xFFFF, 40000};
  write_depth_png(path.string(), d);
  const DepthImage r = read_depth_png(path.string());
  EXPECT_EQ(r.data, d.data);
  fs::remove(path);
}

}  // namespace
}  // namespace vkpose::test
