// Tuning by measurement (engine/tuning.h, engine/tuning_file.h): the tuning file's round trip,
// stale and corrupt files (the rules and one warning), the atomic replace under concurrent
// writers, and the tuner on a small graph whose winners the ops then use.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/gemm.h"
#include "engine/ops/ops.h"
#include "engine/ops/read_path.h"
#include "engine/shader_build.h"
#include "engine/tuning.h"
#include "engine/vector_width.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

namespace fs = std::filesystem;

TuningEntry sample_entry(const std::string& device) {
  TuningEntry e;
  e.key = {device, 0x10005, 0, "Mesa 22.3.6", 512, "0123456789abcdef"};
  e.choices.gemm_tiles[{19200, 96, 384, 1, 1}] = {32, 3, 8, 64, 1};
  e.choices.gemm_read_paths[{19200, 96, 384, 1, 1}] = ReadPath::Texel;
  e.choices.gemm_tiles[{1200, 64, 72, 9, 36}] = {8, 2, 1, 64, 1};
  e.choices.gemm_read_paths[{1200, 64, 72, 9, 36}] = ReadPath::Storage;
  e.choices.attention_variants[{60, 80, 96, 3, 7}] = AttentionQueries::One;
  e.choices.attention_variants[{30, 40, 192, 6, 7}] = AttentionQueries::WindowRow;
  e.choices.conv3x3_winograd[{120, 160, 512, 512}] = false;
  e.choices.conv3x3_winograd[{60, 80, 512, 512}] = true;
  return e;
}

bool same(const TuningEntry& a, const TuningEntry& b) { return a.key == b.key && a.choices == b.choices; }

// A scratch directory, removed afterwards.
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("vkpose_tuning_" + std::to_string(::getpid()) + "_" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

TEST(TuningFile, RoundTripKeepsEveryDeviceAndChoice) {
  const std::vector<TuningEntry> entries = {sample_entry("llvmpipe (LLVM 15.0.6, 512 bits)"), sample_entry("Other \"GPU\"")};
  const std::vector<TuningEntry> back = parse_tuning(tuning_json(entries), "test");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(same(back[0], entries[0]));
  EXPECT_TRUE(same(back[1], entries[1]));
}

TEST(TuningFile, MatchingKeyIsUsedWithoutWarning) {
  TempDir dir;
  const TuningEntry e = sample_entry("dev");
  save_tuning(dir.file("t.json"), e);
  const LoadedTuning t = load_tuning(dir.file("t.json"), e.key);
  EXPECT_EQ(t.status, LoadedTuning::Status::Used);
  EXPECT_EQ(t.warning, "");
  EXPECT_TRUE(t.choices == e.choices);
}

TEST(TuningFile, NoFileIsSilentlyTheRules) {
  TempDir dir;
  const LoadedTuning t = load_tuning(dir.file("absent.json"), sample_entry("dev").key);
  EXPECT_EQ(t.status, LoadedTuning::Status::Absent);
  EXPECT_EQ(t.warning, "");
  EXPECT_EQ(t.choices.size(), 0u);
}

// Each part of the key alone makes the tuning stale: one warning line naming the file.
TEST(TuningFile, AnyKeyMismatchIsStaleWithOneWarning) {
  TempDir dir;
  const TuningEntry e = sample_entry("dev");
  save_tuning(dir.file("t.json"), e);
  std::vector<TuningKey> others(6, e.key);
  others[0].device = "other";
  others[1].vendor_id = 1;
  others[2].device_id = 7;
  others[3].driver = "Mesa 25.0.7";
  others[4].vector_width = 256;
  others[5].shaders = "fedcba9876543210";
  for (const TuningKey& k : others) {
    const LoadedTuning t = load_tuning(dir.file("t.json"), k);
    EXPECT_EQ(t.status, LoadedTuning::Status::Stale) << k.str();
    EXPECT_NE(t.warning.find(dir.file("t.json")), std::string::npos) << t.warning;
    EXPECT_EQ(t.warning.find('\n'), std::string::npos) << t.warning;
    EXPECT_EQ(t.choices.size(), 0u);
  }
}

TEST(TuningFile, CorruptFilesAreTheRulesWithOneWarning) {
  TempDir dir;
  const TuningEntry e = sample_entry("dev");
  const std::string good = tuning_json({e});
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const std::vector<std::string> bad = {
      "", "not json", good.substr(0, good.size() / 2), "[]", "{\"vkpose_tuning\": 2, \"devices\": []}",
      replaced("[32, 3, 8, 64, 1]", "[32, 3, 7, 64, 1]"),   // LOCAL not a multiple of XC
      replaced("[32, 3, 8, 64, 1]", "[32, 3, 8, 64]"),      // a value missing
      replaced("[32, 3, 8, 64, 1]", "[0, 3, 8, 64, 1]"),    // out of range
      replaced("\"M\": 19200", "\"M\": -1"), replaced("\"M\": 19200", "\"M\": 1.5"),
      replaced("\"texel\"", "\"image\""), replaced("\"one\"", "\"two\""),
      replaced("\"heads\": 3", "\"heads\": 5"),              // 96 channels do not split into 5 heads
      replaced("\"vector_width\": 512", "\"vector_width\": \"512\""),
      replaced("\"winograd\": false", "\"winograd\": 0"), replaced("\"cin\": 512", "\"cin\": 2"),
      tuning_json({e, e})};                                 // a device twice
  for (const std::string& text : bad) {
    write_text(dir.file("t.json"), text);
    EXPECT_THROW(parse_tuning(text, "t.json"), Error) << text;
    const LoadedTuning t = load_tuning(dir.file("t.json"), e.key);
    EXPECT_EQ(t.status, LoadedTuning::Status::Corrupt) << text;
    EXPECT_NE(t.warning, "") << text;
    EXPECT_EQ(t.warning.find('\n'), std::string::npos) << t.warning;
    EXPECT_EQ(t.choices.size(), 0u);
  }
  fs::create_directories(dir.file("a_directory"));
  EXPECT_EQ(load_tuning(dir.file("a_directory"), e.key).status, LoadedTuning::Status::Corrupt);
}

TEST(TuningFile, SaveReplacesItsDeviceKeepsOthersAndReplacesACorruptFile) {
  TempDir dir;
  const std::string path = dir.file("sub/t.json");  // the folder is created
  TuningEntry a = sample_entry("a"), b = sample_entry("b");
  save_tuning(path, a);
  save_tuning(path, b);
  a.choices.attention_variants.clear();
  save_tuning(path, a);
  std::ifstream f(path);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::vector<TuningEntry> got = parse_tuning(text, path);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(same(got[0], b));
  EXPECT_TRUE(same(got[1], a));
  write_text(path, "{broken");
  save_tuning(path, b);
  EXPECT_EQ(load_tuning(path, b.key).status, LoadedTuning::Status::Used);
}

// Writers racing on one file: every read in between and the end sees a whole, valid file, and no
// temporary file is left.
TEST(TuningFile, ConcurrentWritersLeaveAValidFile) {
  TempDir dir;
  const std::string path = dir.file("t.json");
  save_tuning(path, sample_entry("first"));
  std::vector<std::thread> writers;
  for (int i = 0; i < 4; ++i)
    writers.emplace_back([&, i] {
      for (int n = 0; n < 20; ++n) save_tuning(path, sample_entry("writer " + std::to_string(i)));
    });
  int reads = 0;
  for (; reads < 200; ++reads) {
    const LoadedTuning t = load_tuning(path, sample_entry("first").key);
    ASSERT_NE(t.status, LoadedTuning::Status::Corrupt) << t.warning;
  }
  for (std::thread& t : writers) t.join();
  std::ifstream f(path);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NO_THROW(parse_tuning(text, path));
  for (const auto& entry : fs::directory_iterator(dir.path))
    EXPECT_EQ(entry.path().filename(), "t.json") << "left behind: " << entry.path();
}

TEST(TuningFile, DefaultPathIsBesideThePipelineCache) {
  const char* saved = std::getenv("XDG_CACHE_HOME");
  const std::string keep = saved ? saved : "";
  setenv("XDG_CACHE_HOME", "/some/cache", 1);
  EXPECT_EQ(default_tuning_path(), "/some/cache/vkpose/tuning.json");
  saved ? setenv("XDG_CACHE_HOME", keep.c_str(), 1) : unsetenv("XDG_CACHE_HOME");
}

TEST_F(VkTest, TuningKeyNamesDeviceDriverVectorWidthAndShaderBuild) {
  const TuningKey k = tuning_key(ctx().caps());
  EXPECT_EQ(k.device, ctx().caps().name);
  EXPECT_EQ(k.driver, ctx().caps().driver_version_string());
  EXPECT_EQ(k.vector_width, lavapipe_vector_width(ctx().caps().name));
  EXPECT_EQ(k.shaders.size(), 16u);
  EXPECT_EQ(k.shaders, shader_build_hash());
}

// A small graph's problems are collected, tuned, and the winners become the ops' choices.
TEST_F(VkTest, TunerTimesEveryCandidateAndItsWinnersAreUsed) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  const int64_t M = 300, N = 40, K = 24;
  TunableProblems problems;
  {
    ProblemCollection collection(ctx());
    Graph g(ctx(), "tune me");
    Tensor a = g.input("a", {DType::F32, {M, K}});
    g.output("c", ops::matmul(g, a, g.constant("b", {K, N}, random_floats(size_t(K * N), 3))));
    auto program = g.compile();
    problems = collection.problems();
  }
  EXPECT_EQ(ctx().caps().preferences.problem_log.gemm, nullptr);  // the collection ended
  const GemmShape shape{M, N, K, 1, 1};
  ASSERT_EQ(problems.gemm.size(), 1u);
  ASSERT_EQ(problems.gemm.begin()->first, shape);
  size_t calls = 0, last_total = 0;
  const TuneResult r = tune_problems(ctx(), problems, {1, 0}, [&](size_t done, size_t total) {
    EXPECT_EQ(done, ++calls);
    last_total = total;
  });
  // Every tile on the rule's read path, then each other read path on the fastest tile.
  const size_t reads = read_path_candidates(ctx().caps()).size();
  EXPECT_EQ(calls, gemm_tile_candidates(ctx().caps(), shape).size() + reads - 1);
  EXPECT_EQ(last_total, calls);
  EXPECT_EQ(r.candidates, calls);
  ASSERT_EQ(r.shapes.size(), 1u);
  EXPECT_EQ(r.shapes[0].default_choice.rfind(GemmTiling::for_problem(ctx().caps(), shape).str(), 0), 0u);
  EXPECT_LE(r.shapes[0].best_ms, r.shapes[0].default_ms);
  EXPECT_TRUE(ctx().caps().preferences.gemm_tiles.empty());  // the context is left as it was
  ASSERT_EQ(r.choices.gemm_tiles.count(shape), 1u);
  EXPECT_EQ(tuned_shape_count(problems, r.choices), 1u);

  const DeviceCaps saved = ctx().caps();
  apply_tuning(ctx(), r.choices);
  EXPECT_EQ(GemmTiling::for_problem(ctx().caps(), shape), r.choices.gemm_tiles.at(shape));
  ctx().narrow_caps(saved);

  // Two tiles a shape, the rule's and the next, then the other read paths.
  const TuneResult two = tune_problems(ctx(), problems, {1, 2}, {});
  EXPECT_EQ(two.candidates, std::min<size_t>(2, gemm_tile_candidates(ctx().caps(), shape).size()) + reads - 1);
}

// A tuned tile the device's workgroup limit refuses makes the file corrupt, not a failed pipeline.
TEST_F(VkTest, TunedTileBeyondTheDeviceIsCorrupt) {
  TempDir dir;
  TuningEntry e;
  e.key = tuning_key(ctx().caps());
  e.choices.gemm_tiles[{64, 64, 64, 1, 1}] = {1, 1, 1, 1024, 1};
  e.choices.gemm_read_paths[{64, 64, 64, 1, 1}] = ReadPath::Texel;
  save_tuning(dir.file("t.json"), e);
  DeviceCaps c = ctx().caps();
  c.max_workgroup_invocations = 256;
  const LoadedTuning t = load_tuning_for(c, dir.file("t.json"));
  EXPECT_EQ(t.status, LoadedTuning::Status::Corrupt);
  EXPECT_EQ(t.choices.size(), 0u);
  EXPECT_NE(t.warning.find("1024 invocations"), std::string::npos) << t.warning;
}

}  // namespace
}  // namespace vkpose::test
