// A write that fails only when the last buffered bytes are flushed (a full disk, a file-size
// limit) is an error, and leaves neither the output nor its temporary file.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <sys/resource.h>
#include <unistd.h>

#include "core/error.h"
#include "src/io/bop_results.h"
#include "models/format/tensor_file.h"

namespace vkpose {
namespace {

namespace fs = std::filesystem;

// Files this process writes may hold at most `bytes` while it lives (SIGXFSZ ignored, so the
// write fails with EFBIG instead of killing the test).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit l = saved_;
    l.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &l);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
};

class OutputWrites : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vkpose-writes-test-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  bool empty_dir() const { return fs::is_empty(dir_); }
  fs::path dir_;
};

TEST_F(OutputWrites, ResultsCsvFailingAtTheFinalFlushIsAnError) {
  const std::vector<BopEstimate> rows(4);  // about 200 bytes: all of it is written at close
  {
    const FileSizeLimit limit(64);
    EXPECT_THROW(write_bop_results((dir_ / "r.csv").string(), rows), Error);
  }
  EXPECT_TRUE(empty_dir());
  EXPECT_NO_THROW(write_bop_results((dir_ / "r.csv").string(), rows));
}

TEST_F(OutputWrites, TensorFileFailingAtTheFinalFlushIsAnError) {
  const std::vector<TensorBlob> blobs = {TensorBlob::f32("a", {8}, std::vector<float>(8, 1.f))};  // 64 + 32 bytes
  {
    const FileSizeLimit limit(80);
    EXPECT_THROW(write_tensor_file((dir_ / "t.safetensors").string(), blobs), Error);
  }
  EXPECT_TRUE(empty_dir());
  EXPECT_NO_THROW(write_tensor_file((dir_ / "t.safetensors").string(), blobs));
}

}  // namespace
}  // namespace vkpose
