// The public API (vkpose/vkpose.h) on the tiny model: both depth encodings, padded rows, the
// frame stream against one-frame-at-a-time, four estimators in four threads, its errors and
// driver faults injected on cue. Each
// Estimator owns a Context with the validation layer on (tests/vk_test.cpp sets
// VKPOSE_VALIDATION=1); a message would be counted when it is destroyed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <thread>
#include <type_traits>

#include <vkpose/vkpose.h>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/fault_injection.h"
#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

const std::string kTiny = test_data_dir() + "/tiny/";

class Api : public ::testing::Test {
 protected:
  void SetUp() override {
    depth = read_depth_png(kTiny + "depth.png");
    const CameraIntrinsics c = parse_camera(kTiny + "camera.json");
    camera = {c.fx, c.fy, c.cx, c.cy};
    messages_before = Context::unclaimed_validation_messages();
  }
  void TearDown() override { EXPECT_EQ(Context::unclaimed_validation_messages(), messages_before) << "validation messages"; }
  DepthU16 view() const { return {depth.data.data(), depth.width, depth.height, 1.0, 0}; }

  DepthImage depth;
  Intrinsics camera;
  int messages_before = 0;
};

void expect_same(const std::vector<Pose>& a, const std::vector<Pose>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id) << what;
    EXPECT_EQ(a[i].found, b[i].found) << what;
    EXPECT_EQ(a[i].R, b[i].R) << what;  // bit-identical: the same computation
    EXPECT_EQ(a[i].t, b[i].t) << what;
    EXPECT_EQ(a[i].points, b[i].points) << what;
  }
}

TEST_F(Api, Uint16AndMetresAndPaddedRowsGiveTheSamePoses) {
  Estimator est(kTiny + "model.vkpw");
  const std::vector<Pose> u16 = est.estimate(view(), camera);
  ASSERT_FALSE(u16.empty());
  EXPECT_GT(est.last_frame().valid_pixels, 0);

  // float32 metres (ROS 32FC1), with NaN where the uint16 has no measurement.
  std::vector<float> metres(depth.data.size());
  for (size_t i = 0; i < metres.size(); ++i) metres[i] = depth.data[i] ? float(depth.data[i] * 0.001) : NAN;
  expect_same(est.estimate(DepthMetres{metres.data(), depth.width, depth.height, 0}, camera), u16, "float32 metres");

  // Rows padded to a stride, and the same depth in 0.1 mm units with its scale.
  const int stride = depth.width + 7;
  std::vector<uint16_t> padded(size_t(stride) * depth.height, 12345), tenths(depth.data.size());
  for (int r = 0; r < depth.height; ++r)
    for (int c = 0; c < depth.width; ++c) padded[size_t(r) * stride + c] = depth.at(r, c);
  expect_same(est.estimate(DepthU16{padded.data(), depth.width, depth.height, 1.0, size_t(stride) * 2}, camera), u16,
              "padded rows");
  for (size_t i = 0; i < tenths.size(); ++i) tenths[i] = uint16_t(std::min(65535, depth.data[i] * 10));
  bool in_range = true;
  for (uint16_t d : depth.data) in_range = in_range && d * 10 <= 65535;
  if (in_range) expect_same(est.estimate(DepthU16{tenths.data(), depth.width, depth.height, 0.1, 0}, camera), u16, "0.1 mm");
}

TEST_F(Api, StreamGivesTheSerialPosesInOrder) {
  Estimator est(kTiny + "model.vkpw");
  // Three different frames: the depth, and the depth with a band of rows or columns removed.
  std::vector<std::vector<uint16_t>> frames(3, depth.data);
  for (int c = 0; c < depth.width; ++c) frames[1][size_t(depth.height / 3) * depth.width + c] = 0;
  for (int r = 0; r < depth.height; ++r) frames[2][size_t(r) * depth.width + depth.width / 2] = 0;
  std::vector<std::vector<Pose>> serial;
  for (const auto& f : frames) serial.push_back(est.estimate(DepthU16{f.data(), depth.width, depth.height, 1.0, 0}, camera));
  for (bool overlap : {true, false}) {
    std::vector<size_t> order;
    est.estimate_stream(
        frames.size(), [&](size_t i) { return StreamFrame{frames[i], depth.width, depth.height, 1.0, camera}; },
        [&](size_t i, const std::vector<Pose>& poses, const FrameStats& stats) {
          order.push_back(i);
          expect_same(poses, serial[i], "stream frame " + std::to_string(i));
          EXPECT_GT(stats.gpu_ms, 0);
        },
        overlap);
    EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2})) << "overlap " << overlap;
  }
}

TEST_F(Api, StreamRethrowsALoaderError) {
  Estimator est(kTiny + "model.vkpw");
  size_t done = 0;
  auto load = [&](size_t i) -> StreamFrame {
    if (i == 2) throw std::runtime_error("frame 2 is unreadable");
    return {depth.data, depth.width, depth.height, 1.0, camera};
  };
  try {
    est.estimate_stream(4, load, [&](size_t, const std::vector<Pose>&, const FrameStats&) { ++done; });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 2 is unreadable");
  }
  EXPECT_LE(done, 2u);
}

TEST_F(Api, FourEstimatorsInFourThreads) {
  std::vector<Pose> alone;
  {
    Estimator est(kTiny + "model.vkpw");
    alone = est.estimate(view(), camera);
  }
  constexpr int kThreads = 4;
  std::vector<Pose> results[kThreads];
  std::string errors[kThreads];
  auto run = [&](int k) {
    try {
      Estimator est(kTiny + "model.vkpw");
      for (int i = 0; i < 2; ++i) results[k] = est.estimate(view(), camera);
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < kThreads; ++k) threads.emplace_back(run, k);
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < kThreads; ++k) {
    EXPECT_EQ(errors[k], "");
    expect_same(results[k], alone, "thread " + std::to_string(k));
  }
}

// Driver failures injected on cue (engine/fault_injection.h): each surfaces as its own error
// class; a lost device or a frame that never finished makes the estimator refuse later frames
// with that reason, while a new estimator on the same device works.
class ApiFaults : public Api {
 protected:
  void TearDown() override {
    inject_fault(FaultPoint::Submit, 0);
    Api::TearDown();
  }
  std::vector<Pose> clean_poses() {
    Estimator est(kTiny + "model.vkpw");
    return est.estimate(view(), camera);
  }
};

template <class Failure>
std::string failure_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Failure& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("another error: ") + e.what();
  }
  return "no error";
}

TEST_F(ApiFaults, ALostDeviceIsDeviceLostAndLaterFramesAreRefused) {
  const std::vector<Pose> want = clean_poses();
  Estimator est(kTiny + "model.vkpw");
  inject_fault(FaultPoint::Submit, 1);
  const std::string lost = failure_of<DeviceLost>([&] { est.estimate(view(), camera); });
  EXPECT_NE(lost.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << lost;
  const std::string refused = failure_of<DeviceLost>([&] { est.estimate(view(), camera); });
  EXPECT_NE(refused.find("failed at an earlier frame"), std::string::npos) << refused;
  EXPECT_NE(refused.find("create a new Estimator"), std::string::npos) << refused;
  Estimator fresh(kTiny + "model.vkpw");
  expect_same(fresh.estimate(view(), camera), want, "a new estimator after the lost device");
}

TEST_F(ApiFaults, AWaitThatTimesOutIsDeviceTimeoutAndLaterFramesAreRefused) {
  const std::vector<Pose> want = clean_poses();
  Estimator est(kTiny + "model.vkpw");
  inject_fault(FaultPoint::Wait, 1);
  const std::string timeout = failure_of<DeviceTimeout>([&] { est.estimate(view(), camera); });
  EXPECT_NE(timeout.find("did not finish within"), std::string::npos) << timeout;
  const std::string refused = failure_of<DeviceTimeout>([&] { est.estimate(view(), camera); });
  EXPECT_NE(refused.find("failed at an earlier frame"), std::string::npos) << refused;
  Estimator fresh(kTiny + "model.vkpw");
  expect_same(fresh.estimate(view(), camera), want, "a new estimator after the timeout");
}

// Device memory that runs out stays out (every allocation from the K-th on fails): the
// estimator's creation falls back to smaller builds and then fails as OutOfDeviceMemory.
TEST_F(ApiFaults, DeviceMemoryThatRunsOutFailsTheEstimatorsCreation) {
  const std::vector<Pose> want = clean_poses();
  for (int nth : {1, 2}) {
    inject_fault(FaultPoint::Allocate, nth);
    const std::string oom = failure_of<OutOfDeviceMemory>([&] { Estimator est(kTiny + "model.vkpw"); });
    EXPECT_NE(oom.find("does not fit the device's memory budget"), std::string::npos) << "allocation " << nth << ": " << oom;
    EXPECT_NE(oom.find("VK_ERROR_OUT_OF_DEVICE_MEMORY"), std::string::npos) << "allocation " << nth << ": " << oom;
  }
  inject_fault(FaultPoint::Allocate, 0);  // the memory is back
  Estimator fresh(kTiny + "model.vkpw");
  expect_same(fresh.estimate(view(), camera), want, "a new estimator after the failed allocation");
}

TEST_F(ApiFaults, AStreamNamesTheFrameThatFailedAndStopsThere) {
  for (bool overlap : {false, true}) {
    Estimator est(kTiny + "model.vkpw");
    inject_fault(FaultPoint::Submit, 3);
    std::vector<size_t> done;
    auto load = [&](size_t) { return StreamFrame{depth.data, depth.width, depth.height, 1.0, camera}; };
    const std::string lost = failure_of<DeviceLost>([&] {
      est.estimate_stream(8, load, [&](size_t i, const std::vector<Pose>&, const FrameStats&) { done.push_back(i); }, overlap);
    });
    const size_t at = lost.find("frame ");
    ASSERT_NE(at, std::string::npos) << lost;
    const size_t failed = std::stoul(lost.substr(at + 6));
    EXPECT_LT(failed, 8u) << lost;
    // Every frame before the failed one was delivered, in order, and none after it.
    std::vector<size_t> before(failed);
    for (size_t i = 0; i < failed; ++i) before[i] = i;
    EXPECT_EQ(done, before) << (overlap ? "overlapped: " : "one after another: ") << lost;
  }
}

// fp16 storage: the pose within a millimetre and a tenth of a degree of fp32's, the memory report
// says which storage ran, and auto is fp32 on this CPU device (lavapipe: fp16 measured slower).
TEST_F(Api, Fp16StorageGivesThePoseOfFp32) {
  Estimator f32(kTiny + "model.vkpw", {.precision = Precision::FP32}), f16(kTiny + "model.vkpw", {.precision = Precision::FP16});
  const std::vector<Pose> a = f32.estimate(view(), camera), b = f16.estimate(view(), camera);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(a[i].found && b[i].found);
    double dt = 0, trace = 0;
    for (int r = 0; r < 3; ++r) {
      dt += (a[i].t[r] - b[i].t[r]) * (a[i].t[r] - b[i].t[r]);
      for (int c = 0; c < 3; ++c) trace += a[i].R[r][c] * b[i].R[r][c];
    }
    EXPECT_LT(std::sqrt(dt), 1e-3);
    EXPECT_LT(std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / M_PI, 0.1);
    EXPECT_NE(a[i].t, b[i].t) << "fp16 gave fp32's pose bit for bit: did it run in fp16?";
  }
  EXPECT_NE(f16.memory_report().find("device memory (fp16 storage)"), std::string::npos) << f16.memory_report();
  EXPECT_NE(f32.memory_report().find("device memory (fp32 storage)"), std::string::npos) << f32.memory_report();
  if (f32.device_name().find("llvmpipe") != std::string::npos) {
    const Estimator automatic(kTiny + "model.vkpw");
    EXPECT_NE(automatic.memory_report().find("(fp32 storage)"), std::string::npos);
  }
}

TEST_F(Api, Errors) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  {  // A device without 16-bit storage refuses fp16 (the Vulkan 1.1 minimum profile has none).
    setenv("VKPOSE_DEVICE_PROFILE", "vulkan-1.1-minimum", 1);
    const std::string e = message([] { Estimator(kTiny + "model.vkpw", {.precision = Precision::FP16}); });
    unsetenv("VKPOSE_DEVICE_PROFILE");
    EXPECT_NE(e.find("cannot run in fp16 on '"), std::string::npos) << e;
    EXPECT_NE(e.find("the device has no 16-bit storage (storageBuffer16BitAccess); use precision fp32 or auto"),
              std::string::npos) << e;
  }
  EXPECT_EQ(message([] { parse_precision("fp8", "--precision"); }), "--precision 'fp8': expected auto, fp32 or fp16");
  EXPECT_NE(message([] { Estimator(kTiny + "nope.vkpw"); }).find("nope.vkpw"), std::string::npos);
  // A device-memory budget the tiny model cannot fit (it needs a few MiB), and one out of range.
  EXPECT_NE(message([] { Estimator(kTiny + "model.vkpw", {.device_memory_mib = 1}); })
                .find("does not fit the device's memory budget in fp16, even without Winograd convolutions"),
            std::string::npos);
  EXPECT_EQ(message([] { Estimator(kTiny + "model.vkpw", {.device_memory_mib = uint64_t(1) << 40}); }),
            "device_memory_mib 1099511627776: at most 16777216 MiB (16 TiB)");
  Estimator est(kTiny + "model.vkpw");
  EXPECT_EQ(message([&] { est.estimate(DepthU16{nullptr, 160, 120, 1.0, 0}, camera); }),
            "depth image: no pixel data (null pointer)");
  EXPECT_EQ(message([&] { est.estimate(DepthU16{depth.data.data(), depth.width, depth.height, 1.0, 10}, camera); }),
            "depth image: row stride 10 bytes is less than a row of " + std::to_string(depth.width) + " pixels");
  EXPECT_EQ(message([&] { est.estimate(DepthU16{depth.data.data(), 40, 30, 1.0, 0}, camera); }),
            "the depth image is 40x30, the model takes " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                ": covering it needs an upscale by 4, at most 2 is allowed");
  EXPECT_NE(message([&] { est.estimate(view(), Intrinsics{0, 500, 80, 60}); }).find("focal"), std::string::npos);
}

// What a caller catches (<vkpose/error.h>): InputError for a file that is missing or not a model,
// DeviceError for the device, here the memory budget (OutOfDeviceMemory, the VkResult kept).
TEST_F(Api, ErrorTypesTellABadFileFromTheDevice) {
  auto kind = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InputError&) {
      return "input";
    } catch (const OutOfDeviceMemory& e) {
      return "out of device memory " + std::to_string(e.vk_result());
    } catch (const DeviceError&) {
      return "device";
    } catch (const std::exception& e) {
      return std::string("other: ") + e.what();
    }
    return "no exception";
  };
  EXPECT_EQ(kind([] { Estimator(kTiny + "nope.vkpw"); }), "input");
  EXPECT_EQ(kind([] { Estimator(kTiny + "depth.png"); }), "input");  // a PNG, not a weights file
  EXPECT_EQ(kind([] { Estimator(kTiny + "model.vkpw", {.device_memory_mib = 1}); }),
            "out of device memory " + std::to_string(VK_ERROR_OUT_OF_DEVICE_MEMORY));
  static_assert(std::is_base_of_v<Error, InputError> && std::is_base_of_v<Error, DeviceError> &&
                std::is_base_of_v<std::runtime_error, Error>);
}

}  // namespace
}  // namespace vkpose
