// The runtime itself: validation hook, device selection, pipeline cache, out-of-memory errors,
// the graph's schedule, memory plan, automatic barriers, replay and profiler.
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "engine/error.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"
#include "engine/pipeline.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

namespace fs = std::filesystem;

TEST_F(VkTest, ValidationLayerReportsMisuse) {
  // A buffer with no usage flags is invalid usage: the layer must report it, which is what
  // makes every other test fail on a validation message.
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = 64;
  info.usage = 0;
  VkBuffer buffer = VK_NULL_HANDLE;
  vkCreateBuffer(ctx().device(), &info, nullptr, &buffer);
  if (buffer) vkDestroyBuffer(ctx().device(), buffer, nullptr);
  auto messages = ctx().take_validation_messages();
  ASSERT_FALSE(messages.empty());
  EXPECT_NE(messages[0].find("usage"), std::string::npos) << messages[0];
}

TEST_F(VkTest, DeviceSelectionByNameAndIndex) {
  ContextOptions by_name;
  by_name.device_selector = "LLVMPIPE";  // case-insensitive substring
  if (ctx().caps().driver_id == VK_DRIVER_ID_MESA_LLVMPIPE) {
    Context c(by_name);
    EXPECT_EQ(c.caps().driver_id, VK_DRIVER_ID_MESA_LLVMPIPE);
  }
  ContextOptions by_index;
  by_index.device_selector = std::to_string(ctx().caps().index);
  EXPECT_EQ(Context(by_index).caps().name, ctx().caps().name);

  ContextOptions missing;
  missing.device_selector = "no-such-gpu";
  try {
    Context c(missing);
    FAIL() << "selected a device that does not exist";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-gpu"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(ctx().caps().name), std::string::npos) << e.what();
  }
  ContextOptions out_of_range;
  out_of_range.device_selector = "999";
  EXPECT_THROW(Context{out_of_range}, Error);
}

TEST_F(VkTest, CapabilityRecordIsFilled) {
  const DeviceCaps& c = ctx().caps();
  EXPECT_FALSE(c.name.empty());
  EXPECT_GE(c.api_version, VK_API_VERSION_1_1);
  EXPECT_GT(c.max_storage_buffer_range, 0u);
  EXPECT_GT(c.subgroup_size, 0u);
  EXPECT_GE(c.max_push_constants_size, 128u);
  if (c.driver_id == VK_DRIVER_ID_MESA_LLVMPIPE && c.profile.empty()) {
    const std::string lavapipe = c.mesa_major() >= 25 ? "lavapipe-mesa25" : "lavapipe";
    EXPECT_EQ(c.preferences.device_class, lavapipe);
    EXPECT_NE(c.summary().find("kernel preferences '" + lavapipe + "'"), std::string::npos);
  }
  EXPECT_NE(c.summary().find(c.name), std::string::npos);
}

// Builds one small pipeline in a fresh context whose cache lives in `dir`; returns whether that
// context found a valid cache there.
bool build_with_cache(const fs::path& dir) {
  setenv("XDG_CACHE_HOME", dir.c_str(), 1);
  // Mesa keeps its own shader cache under XDG_CACHE_HOME too; keep this test to ours.
  setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
  unsetenv("VKPOSE_NO_PIPELINE_CACHE");
  bool loaded;
  {
    Context c;
    loaded = c.pipelines().cache_loaded();
    Graph g(c, "cached");  // any op: its pipeline goes through the cache
    g.output("y", ops::activate(g, g.input("x", {DType::F32, {16}}), {Activation::Relu}));
    g.compile();
    for (const auto& m : c.take_validation_messages()) ADD_FAILURE() << m;
  }
  setenv("VKPOSE_NO_PIPELINE_CACHE", "1", 1);
  unsetenv("MESA_SHADER_CACHE_DISABLE");
  return loaded;
}

TEST_F(VkTest, PipelineCacheIsPersistedAndHeaderChecked) {
  const char* old_home = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old_home ? old_home : "";
  fs::path dir = fs::temp_directory_path() / ("vkpose-cache-test-" + std::to_string(getpid()));
  fs::remove_all(dir);
  EXPECT_FALSE(build_with_cache(dir));  // nothing there yet
  fs::path file;
  for (const auto& e : fs::directory_iterator(dir / "vkpose"))  // Mesa keeps its own cache beside it
    if (e.is_regular_file()) file = e.path();
  ASSERT_FALSE(file.empty()) << "no cache file written under " << dir;
  EXPECT_TRUE(build_with_cache(dir));  // written by the first context, accepted by the second

  {  // a flipped byte in the payload fails the checksum: ignored, not fed to the driver
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    auto size = f.tellg();
    ASSERT_GT(size, 60);
    f.seekp(size - std::streamoff(1));
    char ch = 0x5a;
    f.write(&ch, 1);
  }
  EXPECT_FALSE(build_with_cache(dir));
  fs::resize_file(file, 20);  // truncated
  EXPECT_FALSE(build_with_cache(dir));
  fs::remove_all(dir);
  if (old_home) setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  else unsetenv("XDG_CACHE_HOME");
}

TEST_F(VkTest, OutOfDeviceMemoryNamesTheBuffer) {
  Graph g(ctx(), "too big");
  Tensor x = g.input("frame", {DType::F32, {1024, 1024}});
  g.output("y", ops::activate(g, x, {Activation::Relu}));
  ctx().allocator().set_device_budget(ctx().allocator().stats(MemoryKind::Device).in_use + (1 << 20));
  try {
    g.compile();
    ctx().allocator().set_device_budget(0);
    FAIL() << "no out-of-memory error";
  } catch (const OutOfDeviceMemory& e) {
    ctx().allocator().set_device_budget(0);
    EXPECT_NE(std::string(e.what()).find("frame"), std::string::npos) << e.what();
  }
}

// lavapipe compiles one shader variant per kind of texel view (docs/ARCHITECTURE.md): every
// reservation, so every view, has bits 8-15 of its size set, whatever the tensor's size.
TEST_F(VkTest, ReservedBytesKeepTexelViewsOfOneKind) {
  const Allocator& a = ctx().allocator();
  for (uint64_t b : {1ull, 16ull, 255ull, 256ull, 257ull, 4096ull, 65535ull, 65536ull, 65537ull, 3ull << 16, 1ull << 20,
                     (1ull << 20) + 1, 9437184ull}) {
    const uint64_t r = a.reserved_bytes(b);
    EXPECT_GE(r, b);
    EXPECT_LE(r, b + 2 * a.alignment());
    EXPECT_EQ(r % a.alignment(), 0u) << b;
    EXPECT_NE((r >> 8) & 0xFF, 0u) << b << " reserves " << r;
  }
}

TEST_F(VkTest, MemoryPlanReusesDeadIntermediates) {
  const int64_t n = 1 << 16;
  auto x = random_floats(n, 51);
  Graph g(ctx(), "chain");
  Tensor t = g.input("x", {DType::F32, {n}});
  for (int i = 0; i < 6; ++i) t = ops::activate(g, t, {Activation::LeakyRelu, 0.5f});
  g.output("y", t);
  auto prog = g.compile();
  // Five intermediates of 256 KiB (each reserving 256 bytes more: Allocator::reserved_bytes),
  // at most two alive at once.
  const uint64_t reserved = ctx().allocator().reserved_bytes(n * 4);
  EXPECT_EQ(reserved, n * 4 + 256);
  EXPECT_EQ(prog->memory().intermediate_bytes, 5 * reserved);
  EXPECT_EQ(prog->memory().arena_bytes, 2 * reserved);
  prog->write_input("x", x);
  prog->run();
  auto y = prog->output_f32("y");
  std::vector<double> want(x.begin(), x.end());
  for (double& v : want)
    for (int i = 0; i < 6; ++i) v = v >= 0 ? v : 0.5 * v;
  expect_near_all(y, want, 1e-7, 1e-6, "chain");
}

TEST_F(VkTest, ScheduleDropsDeadNodesAndKeepsDependencies) {
  Graph g(ctx(), "dag");
  Tensor x = g.input("x", {DType::F32, {7, 9}});
  Tensor unused = ops::activate(g, x, {Activation::Gelu}, "dead");
  (void)unused;
  Tensor a = ops::activate(g, x, {Activation::Relu}, "a");
  Tensor b = ops::add(g, a, x, "b");
  g.output("b", b);
  auto prog = g.compile();
  ASSERT_EQ(prog->schedule().size(), 2u);
  EXPECT_NE(prog->schedule()[0].find("'a'"), std::string::npos);
  EXPECT_NE(prog->schedule()[1].find("'b'"), std::string::npos);
}

TEST_F(VkTest, BarriersOnlyWhereDataFlows) {
  auto run = [&](bool dependent) {
    Graph g(ctx(), "barriers");
    Tensor x = g.input("x", {DType::F32, {4096}});
    Tensor y = g.input("y", {DType::F32, {4096}});
    Tensor a = ops::activate(g, x, {Activation::Relu});
    Tensor b = ops::activate(g, dependent ? a : y, {Activation::Relu});
    g.output("a", a);
    g.output("b", b);
    return g.compile()->barrier_count();
  };
  // Independent: one barrier after the input uploads, one before the read-backs, one for host.
  const uint64_t independent = run(false), dependent = run(true);
  EXPECT_EQ(dependent, independent + 1);
}

TEST_F(VkTest, RecordedOnceReplayedWithNewInputs) {
  Graph g(ctx(), "replay");
  Tensor x = g.input("x", {DType::F32, {33, 20}});
  Tensor w = g.constant("w", {20, 12}, random_floats(240, 61));
  g.output("y", ops::matmul(g, x, w, {}, {Activation::Relu}));
  auto prog = g.compile();
  std::vector<float> first;
  for (uint32_t seed : {62u, 63u, 62u}) {
    prog->write_input("x", random_floats(33 * 20, seed));
    prog->run();
    auto y = prog->output_f32("y");
    if (seed == 62u && first.empty()) first = y;
    else if (seed == 62u) EXPECT_EQ(y, first);
    else EXPECT_NE(y, first);
  }
}

TEST_F(VkTest, TimeoutIsAnErrorAndLeavesTheDeviceUsable) {
  auto slow_graph = [&] {  // compile() releases a graph's constants: one graph per program
    auto g = std::make_unique<Graph>(ctx(), "slow graph");
    Tensor a = g->input("a", {DType::F32, {512, 512}});
    g->output("c", ops::matmul(*g, a, g->constant("b", {512, 512}, random_floats(512 * 512, 91))));
    return g;
  };
  {
    auto prog = slow_graph()->compile();
    try {
      prog->run(1);  // 1 ns
      FAIL() << "no timeout";
    } catch (const DeviceError& e) {
      EXPECT_EQ(e.vk_result(), VK_TIMEOUT);
      EXPECT_NE(std::string(e.what()).find("slow graph"), std::string::npos) << e.what();
    }
  }  // destroying the program waits for the GPU: no validation error about objects in use
  auto again = slow_graph()->compile();
  again->write_input("a", random_floats(512 * 512, 92));
  again->run();
}

TEST_F(VkTest, InputAndOutputSizesAreChecked) {
  Graph g(ctx(), "io");
  Tensor x = g.input("depth", {DType::F32, {4, 5}});
  g.output("y", ops::activate(g, x, {Activation::Relu}));
  auto prog = g.compile();
  try {
    prog->write_input("depth", std::vector<float>(19));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("f32[4,5]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(prog->write_input("nope", std::vector<float>(20)), Error);
  std::vector<float> wrong(3);
  EXPECT_THROW(prog->read_output("y", wrong.data(), 12), Error);
}

// A program is addressed by the graph's handles: a tensor that is not an input (or not an
// output) is refused, and a tensor made an output twice is one output.
TEST_F(VkTest, ProgramIsAddressedByHandles) {
  Graph g(ctx(), "handles");
  Tensor x = g.input("x", {DType::F32, {2, 3}});
  Tensor y = ops::activate(g, x, {Activation::Relu});
  Tensor unused = ops::activate(g, x, {Activation::Relu});
  g.output("y", y);
  g.output("y again", y);
  auto prog = g.compile();
  const std::vector<float> in = {-1, 2, -3, 4, -5, 6};
  prog->write_input(x, in);
  prog->run();
  EXPECT_EQ(prog->output_f32(y), (std::vector<float>{0, 2, 0, 4, 0, 6}));
  EXPECT_EQ(prog->output_f32("y"), prog->output_f32(y));
  EXPECT_THROW(prog->output_f32("y again"), Error);  // the first name labels it
  EXPECT_THROW(prog->write_input(y, in), Error);
  EXPECT_THROW(prog->output_f32(unused), Error);
  EXPECT_THROW(prog->output_f32(Tensor{}), Error);
}

TEST_F(VkTest, ProfilerAggregatesPerOp) {
  if (!ctx().caps().timestamps) GTEST_SKIP() << "device has no timestamps";
  Graph g(ctx(), "profiled");
  Tensor x = g.input("x", {DType::F32, {64, 32}});
  Tensor w = g.constant("w", {32, 16}, random_floats(512, 71));
  Tensor y;
  Scope outer, stage1, stage2;
  {
    const auto o = g.scope("outer");
    outer = o.scope();
    {
      const auto s1 = g.scope("stage1");
      stage1 = s1.scope();
      y = ops::matmul(g, x, w);
    }
    const auto s2 = g.scope("stage2");
    stage2 = s2.scope();
    y = ops::activate(g, y, {Activation::Relu});
  }
  g.output("y", ops::activate(g, y, {Activation::Relu}));  // outside every scope
  auto prog = g.compile({.profile = true});
  prog->write_input("x", random_floats(64 * 32, 72));
  prog->run();
  Profile p = prog->profile();
  ASSERT_EQ(p.dispatches.size(), 3u);
  EXPECT_EQ(p.dispatches[0].name, "matmul");
  EXPECT_DOUBLE_EQ(p.dispatches[0].flops, 2.0 * 64 * 16 * 32);
  auto by_name = p.by_name();
  ASSERT_EQ(by_name.size(), 2u);
  auto by_scope = p.by_scope();
  ASSERT_EQ(by_scope.size(), 3u);
  EXPECT_EQ(p.dispatches[0].scope, "outer.stage1");
  EXPECT_EQ(p.dispatches[1].scope, "outer.stage2");
  EXPECT_EQ(p.dispatches[2].scope, "");
  // A scope's time is its dispatches' and those of the scopes inside it.
  EXPECT_DOUBLE_EQ(prog->scope_ms(stage1), p.dispatches[0].ms);
  EXPECT_DOUBLE_EQ(prog->scope_ms(stage2), p.dispatches[1].ms);
  EXPECT_DOUBLE_EQ(prog->scope_ms(outer), p.dispatches[0].ms + p.dispatches[1].ms);
  EXPECT_THROW(prog->scope_ms(Scope{}), Error);
  for (const auto& d : p.dispatches) EXPECT_GE(d.ms, 0.0);
  std::string table = p.table();
  EXPECT_NE(table.find("matmul"), std::string::npos);
  EXPECT_NE(table.find("GFLOP/s"), std::string::npos);
}

// The weights reach the device either written by the host straight into their buffers (where it
// can map them, as on lavapipe) or through one staging chunk reused (a constant larger than a
// chunk in pieces): the same values either way. Each constant's fill runs once and is released
// with what it holds, and every block the program held is returned.
TEST_F(VkTest, WeightUploadUsesABoundedChunkAndReturnsItsBlocks) {
  const int64_t big = int64_t(kUploadChunkBytes / 4) * 5 / 4 + 37, small = 1000;  // 1.25 chunks, awkward
  const std::vector<float> x = random_floats(size_t(big), 81), c = random_floats(size_t(big), 82);
  const std::vector<float> xs = random_floats(size_t(small), 83), cs = random_floats(size_t(small), 84);
  for (const bool staged : {true, false}) {
    SCOPED_TRACE(staged ? "staged upload" : "direct upload where the host can write");
    Context context;  // its own allocator: the staging peak below is this program's
    Allocator& alloc = context.allocator();
    const bool host_writable = alloc.allocate(16, MemoryKind::Device, "probe").host_writable();
    const VkDeviceSize staging_before = alloc.stats(MemoryKind::Staging).reserved_blocks;
    const VkDeviceSize device_before = alloc.stats(MemoryKind::Device).reserved_blocks;
    {
      Graph g(context, "upload");
      Tensor xb = g.input("x", {DType::F32, {big}}), xsmall = g.input("xs", {DType::F32, {small}});
      g.output("y", ops::add(g, xb, g.constant("c", {big}, c)));
      auto token = std::make_shared<int>(0);
      int fills = 0;
      Tensor filled = g.constant("cs", {DType::F32, {small}}, [token, &fills, &cs](void* dst) {
        ++fills;
        std::memcpy(dst, cs.data(), cs.size() * 4);
      });
      g.output("ys", ops::add(g, xsmall, filled));
      auto prog = g.compile({.staged_upload = staged});
      EXPECT_EQ(fills, 1);
      EXPECT_EQ(token.use_count(), 1) << "the fill outlived compile()";
      // Persistent staging for the inputs and outputs (2 x 2 buffers) plus at most one chunk, none
      // when the host writes the device buffers itself.
      const uint64_t io_staging = 2 * (uint64_t(big) + uint64_t(small)) * 4;
      const uint64_t chunk = staged || !host_writable ? kUploadChunkBytes : 0;
      EXPECT_LE(prog->memory().staging_peak_bytes, io_staging + chunk + 4 * alloc.alignment());
      if (staged) EXPECT_GE(prog->memory().staging_peak_bytes, io_staging + kUploadChunkBytes);
      EXPECT_GT(prog->memory().constant_bytes, kUploadChunkBytes);
      prog->write_input("x", x);
      prog->write_input("xs", xs);
      prog->run();
      const std::vector<float> y = prog->output_f32("y"), ys = prog->output_f32("ys");
      for (int64_t i = 0; i < big; ++i) ASSERT_EQ(y[size_t(i)], x[size_t(i)] + c[size_t(i)]) << i;
      for (int64_t i = 0; i < small; ++i) ASSERT_EQ(ys[size_t(i)], xs[size_t(i)] + cs[size_t(i)]) << i;
      // compile() released the constants' fills: a second compile is refused, not wrong.
      try {
        g.compile();
        FAIL() << "a second compile() was accepted";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("compile() uploads the constants once"), std::string::npos) << e.what();
      }
    }
    EXPECT_EQ(alloc.stats(MemoryKind::Staging).reserved_blocks, staging_before);
    EXPECT_EQ(alloc.stats(MemoryKind::Device).reserved_blocks, device_before);
    for (const auto& m : context.take_validation_messages()) ADD_FAILURE() << m;
  }
}

// A program that does not fit the budget is refused before anything is allocated or compiled,
// naming what it needs.
TEST_F(VkTest, DeviceBudgetIsCheckedBeforeAllocating) {
  Allocator& alloc = ctx().allocator();
  Graph g(ctx(), "lean device");
  Tensor x = g.input("x", {DType::F32, {256, 256}});
  g.output("y", ops::matmul(g, x, g.constant("w", {256, 256}, random_floats(256 * 256, 85))));
  const VkDeviceSize in_use = alloc.stats(MemoryKind::Device).in_use;
  alloc.set_device_budget(in_use + (512 << 10));  // 0.5 MiB left; the program needs 0.75 MiB
  try {
    g.compile();
    alloc.set_device_budget(0);
    FAIL() << "no out-of-memory error";
  } catch (const OutOfDeviceMemory& e) {
    alloc.set_device_budget(0);
    const std::string what = e.what();
    // The 256 KiB weight reserves 256 bytes more (Allocator::reserved_bytes): 0.2502 MiB.
    EXPECT_NE(what.find("graph 'lean device' needs 0.8 MiB of device memory (weights 0.3 MiB, activations 0.0 MiB, "
                        "inputs and outputs 0.5 MiB"), std::string::npos) << what;
    EXPECT_NE(what.find("leaves 0.5 MiB"), std::string::npos) << what;
  }
  EXPECT_EQ(alloc.stats(MemoryKind::Device).in_use, in_use);
}

}  // namespace
}  // namespace vkpose::test
