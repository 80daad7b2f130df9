#include "tests/vk_test.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "core/error.h"

namespace vkpose::test {

namespace {
std::unique_ptr<Context> g_context;
}  // namespace

Context& context() {
  if (!g_context) g_context = std::make_unique<Context>(ContextOptions::from_environment());
  return *g_context;
}

void VkTest::SetUp() {
  ASSERT_TRUE(context().validation_enabled()) << "GPU tests must run under the validation layer";
  context().take_validation_messages();  // messages belong to the test that caused them
}

void VkTest::TearDown() {
  for (const std::string& m : context().take_validation_messages()) ADD_FAILURE() << m;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::vector<float> random_floats(size_t n, uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

void expect_near_all(const std::vector<float>& got, const std::vector<double>& want, double atol, double rtol,
                     const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  size_t worst = 0, bad = 0;
  double worst_excess = -1;
  for (size_t i = 0; i < got.size(); ++i) {
    double err = std::abs(double(got[i]) - want[i]), tol = atol + rtol * std::abs(want[i]);
    if (!(err <= tol)) {  // also catches NaN
      ++bad;
      if (!(err - tol <= worst_excess)) worst_excess = err - tol, worst = i;
    }
  }
  EXPECT_EQ(bad, 0u) << what << ": " << bad << " of " << got.size() << " elements out of tolerance; worst at "
                     << worst << ": got " << got[worst] << ", want " << want[worst];
}

}  // namespace vkpose::test

int main(int argc, char** argv) {
  // GPU tests always run under the Khronos validation layer unless explicitly disabled.
  setenv("VKPOSE_VALIDATION", "1", 0);
  setenv("VKPOSE_NO_PIPELINE_CACHE", "1", 0);
  // The kernel rules, whatever the user's tuning file holds (tests that tune name their files):
  // a path under /dev/null, where no file can be read or written.
  setenv("VKPOSE_TUNING_FILE", "/dev/null/no-tuning.json", 1);
  ::testing::InitGoogleTest(&argc, argv);
  const int result = RUN_ALL_TESTS();
  // The shared context goes before the process does, so that the validation layer's object
  // tracker reports every Vulkan object a test (or the engine) left alive: any message then,
  // or left unclaimed by any context of the tests, fails the run.
  vkpose::test::g_context.reset();
  const int unclaimed = vkpose::Context::unclaimed_validation_messages();
  if (unclaimed) std::fprintf(stderr, "vkpose_tests: %d validation message(s) nobody took (above): failing\n", unclaimed);
  return unclaimed ? 1 : result;
}
