// Vulkan objects left alive are found: the validation layer's object tracker reports them when
// the device is destroyed, the context hands the reports on as unclaimed messages, and
// tests/vk_test.cpp's main fails the run on any. This test leaks on purpose and takes them.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include <vkpose/vkpose.h>

#include "engine/device.h"
#include "tests/vk_test.h"

namespace vkpose {
namespace {

TEST(LeakCheck, AVulkanObjectLeftAliveIsReportedAtDeviceDestruction) {
  ASSERT_TRUE(Context::take_unclaimed_validation_messages().empty());
  auto ctx = std::make_unique<Context>(ContextOptions::from_environment());
  ASSERT_TRUE(ctx->validation_enabled());
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = 256;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer leaked = VK_NULL_HANDLE;
  ASSERT_EQ(vkCreateBuffer(ctx->device(), &info, nullptr, &leaked), VK_SUCCESS);
  ctx.reset();
  const std::vector<std::string> reports = Context::take_unclaimed_validation_messages();
  ASSERT_FALSE(reports.empty()) << "the leaked VkBuffer was not reported";
  EXPECT_TRUE(std::any_of(reports.begin(), reports.end(),
                          [](const std::string& m) { return m.find("VkBuffer") != std::string::npos; }))
      << reports.front();
}

TEST(LeakCheck, AnEstimatorLeavesNoVulkanObjectAndNoDevice) {
  const int devices = Context::live_contexts();
  {
    Estimator est(std::string(VKPOSE_TEST_DATA_DIR) + "/tiny/model.vkpw");
    EXPECT_EQ(Context::live_contexts(), devices + 1);
    const ModelSummary& m = est.model();
    std::vector<uint16_t> depth(size_t(m.input_width) * size_t(m.input_height), 800);
    est.estimate(DepthU16{depth.data(), m.input_width, m.input_height}, {120, 120, m.input_width / 2.0, m.input_height / 2.0});
  }
  EXPECT_EQ(Context::live_contexts(), devices);
  EXPECT_EQ(Context::unclaimed_validation_messages(), 0) << Context::take_unclaimed_validation_messages().front();
}

}  // namespace
}  // namespace vkpose
