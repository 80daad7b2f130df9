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
#include "engine/fault_injection.h"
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
  e.key = {device, 0x10005, 0, "Mesa 22.3.6", 512, "0123456789abcdef", "", "fp32"};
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
  std::vector<TuningKey> others(8, e.key);
  others[0].device = "other";
  others[1].vendor_id = 1;
  others[2].device_id = 7;
  others[3].driver = "Mesa 25.0.7";
  others[4].vector_width = 256;
  others[5].shaders = "fedcba9876543210";
  others[6].profile = "mali-g610";
  others[7].precision = "fp16";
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
      replaced(", \"profile\": \"\"", ""), replaced("\"precision\": \"fp32\"", "\"precision\": 32"),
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

// Writers racing on one file: every read in between and the end sees a whole, valid file that
// holds every writer's entry, and no temporary file is left.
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
  EXPECT_EQ(load_tuning(path, sample_entry("first").key).status, LoadedTuning::Status::Used);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(load_tuning(path, sample_entry("writer " + std::to_string(i)).key).status, LoadedTuning::Status::Used) << i;
  for (const auto& entry : fs::directory_iterator(dir.path))
    EXPECT_EQ(entry.path().filename(), "t.json") << "left behind: " << entry.path();
}

// Sets an environment variable (or unsets it: nullptr) while it lives.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name), had_(std::getenv(name) != nullptr) {
    if (had_) saved_ = std::getenv(name);
    value ? setenv(name, value, 1) : unsetenv(name);
  }
  ~ScopedEnv() { had_ ? setenv(name_, saved_.c_str(), 1) : unsetenv(name_); }

 private:
  const char* name_;
  bool had_;
  std::string saved_;
};

TEST(TuningFile, DefaultPathIsBesideThePipelineCacheUnlessNamed) {
  const ScopedEnv file("VKPOSE_TUNING_FILE", nullptr), cache("XDG_CACHE_HOME", "/some/cache");
  EXPECT_EQ(default_tuning_path(), "/some/cache/vkpose/tuning.json");
  const ScopedEnv named("VKPOSE_TUNING_FILE", "/etc/robot/tuning.json");
  EXPECT_EQ(default_tuning_path(), "/etc/robot/tuning.json");
}

TEST_F(VkTest, TuningKeyNamesDeviceDriverVectorWidthShaderBuildProfileAndPrecision) {
  const TuningKey k = tuning_key(ctx().caps(), "fp16");
  EXPECT_EQ(k.device, ctx().caps().name);
  EXPECT_EQ(k.driver, ctx().caps().driver_version_string());
  EXPECT_EQ(k.vector_width, lavapipe_vector_width(ctx().caps().name));
  EXPECT_EQ(k.shaders.size(), 16u);
  EXPECT_EQ(k.shaders, shader_build_hash());
  EXPECT_EQ(k.profile, ctx().caps().profile);
  EXPECT_EQ(k.precision, "fp16");
  DeviceCaps emulated = ctx().caps();
  emulated.profile += "another profile";
  EXPECT_NE(tuning_key(emulated, "fp16"), k);  // a profile's tuning is its own
}

// The tunable problems of a graph of one 300x40x24 matmul, collected while it is built.
constexpr int64_t kTuneM = 300, kTuneN = 40, kTuneK = 24;
TunableProblems one_matmul_problems(Context& ctx) {
  ProblemCollection collection(ctx);
  Graph g(ctx, "tune me");
  Tensor a = g.input("a", {DType::F32, {kTuneM, kTuneK}});
  g.output("c", ops::matmul(g, a, g.constant("b", {kTuneK, kTuneN}, random_floats(size_t(kTuneK * kTuneN), 3))));
  auto program = g.compile();
  return collection.problems();
}

// A small graph's problems are collected, tuned, and the winners become the ops' choices.
TEST_F(VkTest, TunerTimesEveryCandidateAndItsWinnersAreUsed) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  const TunableProblems problems = one_matmul_problems(ctx());
  EXPECT_EQ(ctx().caps().preferences.problem_log.gemm, nullptr);  // the collection ended
  const GemmShape shape{kTuneM, kTuneN, kTuneK, 1, 1};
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
  const TunedShape& row = r.shapes[0];
  EXPECT_EQ(row.default_choice.rfind(GemmTiling::for_problem(ctx().caps(), shape).str(), 0), 0u);
  EXPECT_TRUE(ctx().caps().preferences.gemm_tiles.empty());  // the context is left as it was
  EXPECT_TRUE(r.failed.empty());
  // A choice is kept only where it beat the rule's by 10 %; otherwise the shape follows the rules.
  if (r.choices.gemm_tiles.count(shape)) {
    EXPECT_LT(row.best_ms, 0.9 * row.default_ms);
    EXPECT_NE(row.best_choice, row.default_choice);
    EXPECT_EQ(row.best_choice.rfind(r.choices.gemm_tiles.at(shape).str(), 0), 0u) << row.best_choice;
    EXPECT_EQ(tuned_shape_count(problems, r.choices), 1u);
  } else {
    EXPECT_EQ(row.best_choice, row.default_choice);
    EXPECT_EQ(row.best_ms, row.default_ms);
    EXPECT_EQ(tuned_shape_count(problems, r.choices), 0u);
  }

  // A tuning's tile becomes the op's choice (a wider shape: this one has one tile that fits).
  const GemmShape wide{640, 64, 64, 1, 1};
  const std::vector<GemmTiling> tiles = gemm_tile_candidates(ctx().caps(), wide);
  ASSERT_GE(tiles.size(), 2u);
  TunedChoices chosen;
  chosen.gemm_tiles[wide] = tiles[1];
  const DeviceCaps saved = ctx().caps();
  apply_tuning(ctx(), chosen);
  EXPECT_EQ(GemmTiling::for_problem(ctx().caps(), wide), tiles[1]);
  ctx().narrow_caps(saved);

  // Two tiles a shape, the rule's and the next, then the other read paths.
  const TuneResult two = tune_problems(ctx(), problems, {1, 2}, {});
  EXPECT_EQ(two.candidates, std::min<size_t>(2, gemm_tile_candidates(ctx().caps(), shape).size()) + reads - 1);
}

// A tuned choice that is not among the build's candidates on the device (a tile its workgroup
// limit refuses, a tile of no candidate list, a read path it lacks) makes the file stale: the
// rules and one warning, not a pipeline the tuner never timed.
TEST_F(VkTest, TunedChoiceOutsideTheCandidatesIsStale) {
  const GemmShape shape{640, 64, 64, 1, 1};
  const std::vector<GemmTiling> tiles = gemm_tile_candidates(ctx().caps(), shape);
  ASSERT_GE(tiles.size(), 2u);
  auto load = [&](const DeviceCaps& c, GemmTiling tile, ReadPath read) {
    TempDir dir;
    TuningEntry e;
    e.key = tuning_key(c, "fp32");
    e.choices.gemm_tiles[shape] = tile;
    e.choices.gemm_read_paths[shape] = read;
    save_tuning(dir.file("t.json"), e);
    return load_tuning_for(c, "fp32", dir.file("t.json"));
  };
  const LoadedTuning good = load(ctx().caps(), tiles[1], ReadPath::Storage);
  EXPECT_EQ(good.status, LoadedTuning::Status::Used) << good.warning;

  DeviceCaps small = ctx().caps();
  small.max_workgroup_invocations = 32;  // below every lavapipe candidate's 64 invocations
  for (const LoadedTuning& t : {load(small, tiles[1], ReadPath::Storage), load(ctx().caps(), {64, 16, 1, 64, 16}, ReadPath::Storage)}) {
    EXPECT_EQ(t.status, LoadedTuning::Status::Stale);
    EXPECT_EQ(t.choices.size(), 0u);
    EXPECT_NE(t.warning.find("not one of this build's candidates"), std::string::npos) << t.warning;
    EXPECT_EQ(t.warning.find('\n'), std::string::npos) << t.warning;
  }
  DeviceCaps storage_only = ctx().caps();
  storage_only.preferences.read_path = ReadPath::Storage;
  storage_only.max_texel_buffer_elements = 0;
  if (read_path_candidates(storage_only).size() == 1) {
    const LoadedTuning t = load(storage_only, tiles[1], ReadPath::Texel);
    EXPECT_EQ(t.status, LoadedTuning::Status::Stale);
    EXPECT_NE(t.warning.find("texel reads"), std::string::npos) << t.warning;
  }
}

// A candidate that fails (here device memory runs out once the rule's choice was timed) counts as
// the slowest and is listed; the rule's choice stays.
TEST_F(VkTest, TunerListsFailedCandidatesAndKeepsTheRule) {
  if (std::getenv("VKPOSE_GEMM_TILE")) GTEST_SKIP() << "VKPOSE_GEMM_TILE forces the tile";
  const TunableProblems problems = one_matmul_problems(ctx());
  TuneResult r;
  try {
    r = tune_problems(ctx(), problems, {1, 3}, [](size_t done, size_t) {
      if (done == 1) inject_fault(FaultPoint::Allocate, 1);
    });
  } catch (...) {
    inject_fault(FaultPoint::Allocate, 0);
    throw;
  }
  inject_fault(FaultPoint::Allocate, 0);
  ASSERT_EQ(r.shapes.size(), 1u);
  EXPECT_EQ(r.failed.size(), r.candidates - 1);
  ASSERT_FALSE(r.failed.empty());
  EXPECT_EQ(r.failed[0].rfind("gemm 300x40x24: ", 0), 0u) << r.failed[0];
  EXPECT_EQ(r.shapes[0].best_choice, r.shapes[0].default_choice);
  EXPECT_EQ(r.choices.size(), 0u);
}

}  // namespace
}  // namespace vkpose::test
