// The KNN op against a plain float32 reference on random odd sizes (with duplicated points, so
// ties at equal distance occur), against the exact float64 KNN of the Python reference on the
// golden point sets, and SliceRows.
#include <random>

#include "engine/error.h"
#include "engine/graph.h"
#include "engine/ops/knn.h"
#include "src/tensor_file.h"
#include "tests/reference_preprocess.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

std::vector<int32_t> run_knn(Context& ctx, const std::vector<float>& s, int sc, const std::vector<float>& q, int qc, int k) {
  Graph g(ctx, "knn");
  const int64_t m = int64_t(s.size()) / sc, nq = int64_t(q.size()) / qc;
  Tensor ts = g.input("s", {DType::F32, {m, sc}}), tq = g.input("q", {DType::F32, {nq, qc}});
  g.output("nei", ops::knn(g, ts, tq, k));
  auto prog = g.compile();
  prog->write_input("s", s);
  prog->write_input("q", q);
  prog->run();
  std::vector<int32_t> out(size_t(nq * k));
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
    EXPECT_EQ(run_knn(ctx(), s, c.sc, q, c.qc, c.k), ref_knn_f32(s, c.sc, q, c.qc, c.k))
        << "m=" << c.m << " nq=" << c.nq << " k=" << c.k << " support cols " << c.sc << " query cols " << c.qc;
  }
}

TEST_F(VkTest, KnnSelfQueryPutsEachPointFirst) {
  const std::vector<float> p = random_floats(size_t(999 * 4), 9);
  const std::vector<int32_t> nei = run_knn(ctx(), p, 4, p, 4, 16);
  for (int i = 0; i < 999; ++i) ASSERT_EQ(nei[size_t(i) * 16], i) << "row " << i;
}

TEST_F(VkTest, KnnEqualsExactKnnOnGoldenLevels) {
  for (const std::string dir : {std::string(VKPOSE_TEST_DATA_DIR) + "/tiny", std::string(VKPOSE_GOLDEN_LM_DIR)}) {
    auto f = TensorFile::open(dir + "/golden.safetensors");
    for (int i = 0; i < 4; ++i) {
      const std::string s = std::to_string(i);
      const std::vector<float> xyz = f->get("pre.cld_xyz" + s).to_f32();
      const int64_t n = int64_t(xyz.size()) / 3;
      const std::vector<float> next(xyz.begin(), xyz.begin() + (n / 4) * 3);
      const std::vector<int32_t> nei = run_knn(ctx(), xyz, 3, xyz, 3, 16), interp = run_knn(ctx(), next, 3, xyz, 3, 1);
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
