// The KNN op against a plain float32 reference on random odd sizes (with duplicated points, so
// ties at equal distance occur), on clouds that stress its grid (clusters far apart, piles of
// duplicates, flat and collinear clouds, queries outside the support's box), as a self-KNN on one
// tensor, against the exact float64 KNN of the Python reference on the golden point sets, and
// SliceRows.
#include <random>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/ops/knn.h"
#include "models/format/tensor_file.h"
#include "tests/knn_runner.h"
#include "tests/reference_preprocess.h"
#include "tests/test_data.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

using Method = Knn::Method;

// Support and query as one tensor (the op's self-KNN path).
std::vector<int32_t> run_self_knn(Context& ctx, const std::vector<float>& p, int c, int k, Method method = Method::Grid) {
  Graph g(ctx, "self knn");
  const int64_t m = int64_t(p.size()) / c;
  Tensor t = g.input("p", {DType::F32, {m, c}});
  g.output("nei", g.add1(std::make_unique<Knn>(k, method), {t, t}));
  auto prog = g.compile();
  prog->write_input("p", p);
  prog->run();
  std::vector<int32_t> out(size_t(m * k));
  prog->read_output("nei", out.data(), out.size() * 4);
  return out;
}

// Points on a coarse grid (many exactly equal distances) plus exact duplicates.
std::vector<float> grid_points(int64_t n, int c, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> cell(-6, 6);
  std::vector<float> p(size_t(n * c), 0.f);
  for (int64_t i = 0; i < n; ++i) {
    if (i > 4 && rng() % 5 == 0) {  // duplicate an earlier point
      const int64_t j = int64_t(rng() % uint32_t(i));
      for (int d = 0; d < 3; ++d) p[size_t(i * c + d)] = p[size_t(j * c + d)];
      continue;
    }
    for (int d = 0; d < 3; ++d) p[size_t(i * c + d)] = 0.01f * float(cell(rng));
  }
  return p;
}

TEST_F(VkTest, KnnMatchesReferenceOnRandomPoints) {
  struct Case { int64_t m, nq; int k, sc, qc; bool grid; } cases[] = {
      {16, 1, 16, 4, 4, false}, {1021, 333, 16, 4, 4, false}, {517, 517, 16, 3, 3, true},
      {1000, 777, 16, 4, 3, true}, {131, 261, 1, 4, 4, true}, {75, 301, 1, 3, 4, false}, {97, 50, 7, 4, 4, true}};
  for (const Case& c : cases) {
    const std::vector<float> s = c.grid ? grid_points(c.m, c.sc, 5) : random_floats(size_t(c.m * c.sc), 3);
    const std::vector<float> q = c.grid ? grid_points(c.nq, c.qc, 6) : random_floats(size_t(c.nq * c.qc), 4);
    const std::vector<int32_t> want = ref_knn_f32(s, c.sc, q, c.qc, c.k);
    EXPECT_EQ(run_knn(ctx(), s, c.sc, q, c.qc, c.k, Method::BruteForce), want) << "brute force, m=" << c.m;
    EXPECT_EQ(run_knn(ctx(), s, c.sc, q, c.qc, c.k), want)
        << "m=" << c.m << " nq=" << c.nq << " k=" << c.k << " support cols " << c.sc << " query cols " << c.qc;
  }
}

// n points with 4 columns: `clusters` tight Gaussian blobs (sigma 1 mm) whose centres are `spread`
// metres apart, a share of exact duplicates of earlier points, and optionally flattened to z = 1
// (flat) or to a line along x (line).
std::vector<float> clustered_points(int64_t n, int clusters, float spread, uint32_t seed, int flatten = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> blob(0.f, 1e-3f);
  std::vector<float> centre(size_t(clusters) * 3);
  for (float& v : centre) v = spread * float(rng() % 1000) / 1000.f;
  std::vector<float> p(size_t(n) * 4, 0.f);
  for (int64_t i = 0; i < n; ++i) {
    float* r = &p[size_t(i) * 4];
    if (i > 0 && rng() % 3 == 0) {
      const int64_t j = int64_t(rng() % uint32_t(i));
      for (int d = 0; d < 3; ++d) r[d] = p[size_t(j) * 4 + d];
      continue;
    }
    const size_t c = rng() % uint32_t(clusters);
    for (int d = 0; d < 3; ++d) r[d] = centre[c * 3 + d] + blob(rng);
    if (flatten >= 1) r[2] = 1.f;
    if (flatten >= 2) r[1] = 0.f;
  }
  return p;
}

TEST_F(VkTest, KnnMatchesReferenceOnHardClouds) {
  struct Case { const char* what; int64_t m; int clusters; float spread; int flatten; int k; } cases[] = {
      {"two blobs 1 km apart", 1001, 2, 1000.f, 0, 16}, {"50 blobs in 3 m", 3333, 50, 3.f, 0, 16},
      {"flat", 777, 5, 0.5f, 1, 16},  {"collinear", 515, 3, 2.f, 2, 7},
      {"blobs, 1-NN", 2049, 7, 10.f, 0, 1}};
  for (const Case& c : cases) {
    const std::vector<float> s = clustered_points(c.m, c.clusters, c.spread, 21, c.flatten);
    // Queries: other points of the same kind, plus some far outside the support's box.
    std::vector<float> q = clustered_points(c.m / 3, c.clusters, c.spread, 22, c.flatten);
    for (size_t i = 0; i < q.size(); i += 4 * 17) q[i] = -5000.f;
    EXPECT_EQ(run_knn(ctx(), s, 4, q, 4, c.k), ref_knn_f32(s, 4, q, 4, c.k)) << c.what;
    EXPECT_EQ(run_self_knn(ctx(), s, 4, c.k), ref_knn_f32(s, 4, s, 4, c.k)) << c.what << ", self-KNN";
  }
}

TEST_F(VkTest, KnnOfIdenticalPointsIsTheLowestIndices) {
  const std::vector<float> p(size_t(70 * 3), 0.25f);
  const std::vector<int32_t> nei = run_self_knn(ctx(), p, 3, 16);
  for (int i = 0; i < 70; ++i)
    for (int j = 0; j < 16; ++j) ASSERT_EQ(nei[size_t(i * 16 + j)], j) << "row " << i;
}

TEST_F(VkTest, KnnSelfOnOneTensorMatchesReference) {
  struct Case { int64_t m; int k, c; bool grid; } cases[] = {{1021, 16, 4, false}, {517, 16, 3, true}, {333, 1, 4, true}, {65, 64, 4, false}};
  for (const Case& c : cases) {
    const std::vector<float> p = c.grid ? grid_points(c.m, c.c, 8) : random_floats(size_t(c.m * c.c), 8);
    EXPECT_EQ(run_self_knn(ctx(), p, c.c, c.k), ref_knn_f32(p, c.c, p, c.c, c.k)) << "m=" << c.m << " k=" << c.k;
  }
}

TEST_F(VkTest, KnnSelfQueryPutsEachPointFirst) {
  const std::vector<float> p = random_floats(size_t(999 * 4), 9);
  const std::vector<int32_t> nei = run_knn(ctx(), p, 4, p, 4, 16);
  for (int i = 0; i < 999; ++i) ASSERT_EQ(nei[size_t(i) * 16], i) << "row " << i;
}

TEST_F(VkTest, KnnEqualsExactKnnOnGoldenLevels) {
  for (const std::string& dir : {test_data_dir() + "/tiny", golden_lm_dir()}) {
    auto f = TensorFile::open(dir + "/golden.safetensors");
    for (int i = 0; i < 4; ++i) {
      const std::string s = std::to_string(i);
      const std::vector<float> xyz = f->get("pre.cld_xyz" + s).to_f32();
      const int64_t n = int64_t(xyz.size()) / 3;
      const std::vector<float> next(xyz.begin(), xyz.begin() + (n / 4) * 3);
      // As the preprocessing graph calls it (one tensor for the self-KNN, automatic method).
      Graph g(ctx(), "levels");
      const Tensor t = g.input("xyz", {DType::F32, {n, 3}}), tn = g.input("next", {DType::F32, {n / 4, 3}});
      g.output("nei", ops::knn(g, t, t, 16));
      g.output("interp", ops::knn(g, tn, t, 1));
      auto prog = g.compile();
      prog->write_input("xyz", xyz);
      prog->write_input("next", next);
      prog->run();
      std::vector<int32_t> nei(static_cast<size_t>(n) * 16), interp(static_cast<size_t>(n));
      prog->read_output("nei", nei.data(), nei.size() * 4);
      prog->read_output("interp", interp.data(), interp.size() * 4);
      // Float32 distances: only points at the same distance within float32 rounding may swap.
      const int64_t ties = expect_knn_equivalent(nei, f->get("pre.cld_nei_idx" + s).to_i32(), xyz, xyz, 16, 1e-6,
                                                 dir + " nei" + s);
      const int64_t iti = expect_knn_equivalent(interp, f->get("pre.cld_interp_idx" + s).to_i32(), next, xyz, 1, 1e-6,
                                                dir + " interp" + s);
      std::printf("[ knn ] %s level %d (%lld points): %lld nei rows and %lld interp rows differ, all at ties\n",
                  dir.c_str(), i, (long long)n, (long long)ties, (long long)iti);
    }
  }
}

TEST_F(VkTest, KnnRejectsBadShapes) {
  Graph g(ctx(), "bad");
  Tensor s = g.input("s", {DType::F32, {10, 4}}), q2 = g.input("q", {DType::F32, {5, 2}});
  Tensor i = g.input("i", {DType::I32, {10, 4}});
  EXPECT_THROW(ops::knn(g, s, s, 16), Error);  // k > support points
  EXPECT_THROW(ops::knn(g, s, q2, 4), Error);  // 2 columns
  EXPECT_THROW(ops::knn(g, i, s, 4), Error);   // not f32
  EXPECT_THROW(ops::knn(g, g.input("big", {DType::F32, {Knn::kMaxSupport + 1, 4}}), s, 4), Error);
  EXPECT_THROW(ops::slice_rows(g, s, 11), Error);
}

TEST_F(VkTest, SliceRowsCopiesThePrefix) {
  const std::vector<float> x = random_floats(37 * 3, 11);
  Graph g(ctx(), "slice");
  Tensor t = g.input("x", {DType::F32, {37, 3}});
  g.output("y", ops::slice_rows(g, t, 13));
  auto prog = g.compile();
  prog->write_input("x", x);
  prog->run();
  EXPECT_EQ(prog->output_f32("y"), std::vector<float>(x.begin(), x.begin() + 13 * 3));
}

}  // namespace
}  // namespace vkpose::test
