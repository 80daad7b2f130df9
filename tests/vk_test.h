// Shared fixture for GPU tests: one Context for the whole test binary (validation layer on),
// and every test fails if the validation layer reported anything while it ran.
#pragma once
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "engine/device.h"

namespace vkpose::test {

Context& context();

class VkTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  Context& ctx() { return context(); }
};

std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f);

// The message of the vkpose::Error `f` throws; "" when it throws none.
std::string error_of(const std::function<void()>& f);

// Fails with the worst element when |got - want| > atol + rtol * |want| anywhere.
void expect_near_all(const std::vector<float>& got, const std::vector<double>& want, double atol, double rtol,
                     const std::string& what);

}  // namespace vkpose::test
