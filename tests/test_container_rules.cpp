// The .vkpw container's own rules (weights_converter/README.md), enforced by TensorFile::open:
// a 64-byte padded header, 64-byte aligned tensors tiling the data section with zero padding,
// nothing after the last tensor; and the data checksum behind `vkpose info --verify`.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "core/error.h"
#include "models/format/sha256.h"
#include "models/format/tensor_file.h"

namespace vkpose {
namespace {

namespace fs = std::filesystem;

class ContainerRules : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vkpose-container-test-" + std::to_string(getpid()));
    fs::create_directories(dir_);
    path_ = (dir_ / "t.safetensors").string();
    write_tensor_file(path_, {TensorBlob::f32("a", {3}, {1, 2, 3}), TensorBlob::f32("b", {2}, {4, 5})});
    std::ifstream f(path_, std::ios::binary);
    bytes_.assign(std::istreambuf_iterator<char>(f), {});
    std::memcpy(&header_len_, bytes_.data(), 8);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string header() const { return bytes_.substr(8, header_len_); }
  // Writes `header` (padded to the 64-byte boundary) followed by `data`; returns open()'s error.
  std::string open_error(std::string h, const std::string& data) {
    while ((8 + h.size()) % 64) h += ' ';
    const uint64_t n = h.size();
    std::ofstream f(path_, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(&n), 8);
    f << h << data;
    f.close();
    try {
      TensorFile::open(path_);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  std::string data() const { return bytes_.substr(8 + header_len_); }

  fs::path dir_;
  std::string path_, bytes_;
  uint64_t header_len_ = 0;
};

TEST_F(ContainerRules, TheWriterFollowsThem) { EXPECT_EQ(open_error(header(), data()), ""); }

TEST_F(ContainerRules, MisalignedOffsetIsRefused) {
  const std::string h = R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[4,16]}})";
  EXPECT_NE(open_error(h, std::string(16, '\0')).find("tensor 'a': data offset 4 is not 64-byte aligned"), std::string::npos);
}

TEST_F(ContainerRules, UnpaddedHeaderIsRefused) {
  std::string file = bytes_;
  const uint64_t shorter = header_len_ - 1;
  std::memcpy(file.data(), &shorter, 8);
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << file;
  EXPECT_THROW(TensorFile::open(path_), Error);
}

TEST_F(ContainerRules, ExtraGapIsRefused) {
  const std::string h = R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,12]},"b":{"dtype":"F32","shape":[2],"data_offsets":[128,136]}})";
  EXPECT_NE(open_error(h, std::string(136, '\0')).find("116 bytes between tensor 'a' and tensor 'b'"), std::string::npos);
}

TEST_F(ContainerRules, NonZeroPaddingIsRefused) {
  std::string d = data();
  d[20] = 1;  // between a (12 bytes) and b (at 64)
  EXPECT_NE(open_error(header(), d).find("non-zero padding before tensor 'b'"), std::string::npos);
}

TEST_F(ContainerRules, TrailingBytesAreRefused) {
  EXPECT_NE(open_error(header(), data() + "hidden").find("6 bytes after the last tensor"), std::string::npos);
}

TEST_F(ContainerRules, ChecksumIsVerified) {
  const std::string d = data();
  std::string h = header();
  while (!h.empty() && h.back() == ' ') h.pop_back();
  const std::string sum = sha256_hex(reinterpret_cast<const uint8_t*>(d.data()), d.size());
  const std::string with_sum = R"({"__metadata__":{"vkpose.data_sha256":")" + sum + "\"}," + h.substr(1);
  ASSERT_EQ(open_error(with_sum, d), "");
  EXPECT_NO_THROW(TensorFile::open(path_)->verify_data_checksum());
  std::string flipped = d;
  flipped[1] ^= 1;
  ASSERT_EQ(open_error(with_sum, flipped), "");  // a finite value: only the checksum sees it
  EXPECT_THROW(TensorFile::open(path_)->verify_data_checksum(), Error);
  ASSERT_EQ(open_error(h, d), "");
  EXPECT_THROW(TensorFile::open(path_)->verify_data_checksum(), Error);  // none recorded
}

}  // namespace
}  // namespace vkpose
