// Depth preprocessing at 480x640 on a real Kinect frame (tests/data/real/pcl_kinect_milk_scene,
// run from the repository root): normals + angle image and the 16-NN of each point level on
// vkpose (GPU timestamps), against the Python reference of the same stages timed in the same run
// (numpy normalSpeed/angles from weights_converter/reference/preprocess.py, and a KD-tree KNN —
// scipy's cKDTree with 2 workers, standing in for the official nanoflann/OpenMP KD-tree).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "engine/device.h"
#include "engine/graph.h"
#include "engine/ops/knn.h"
#include "src/preprocess/back_projection.h"
#include "src/preprocess/depth_fill.h"
#include "src/preprocess/point_selection.h"
#include "models/preprocess/preprocess_graph.h"
#include "models/preprocess/preprocess_ops.h"

namespace {

using namespace vkpose;

constexpr const char* kFrame = VKPOSE_TEST_DATA_DIR "/real/pcl_kinect_milk_scene/depth_mm.png";
constexpr float kFx = 525.f, kFy = 525.f, kCx = 319.5f, kCy = 239.5f;
constexpr uint32_t kSeed = 7;

Context& context() {
  static Context ctx;
  return ctx;
}

ModelConfig lm_config() {
  ModelConfig c;
  c.dataset = "linemod";
  c.randla_sub_ratio = {4, 4, 4, 4};
  return c;
}

struct Frame {
  std::vector<float> filled;
  std::vector<int32_t> choose;
  std::vector<std::vector<float>> xyz;  // per level, [N_i, 4]
};

const Frame& frame() {
  static Frame f = [] {
    const cv::Mat img = cv::imread(kFrame, cv::IMREAD_UNCHANGED);
    if (img.type() != CV_16U) throw std::runtime_error(std::string(kFrame) + ": cannot read (run from the repository root)");
    const ModelConfig c = lm_config();
    Frame fr;
    fr.filled = fill_depth(std::vector<uint16_t>(img.begin<uint16_t>(), img.end<uint16_t>()), 480, 640, c);
    fr.choose = select_points(fr.filled, c.n_points, kSeed);
    const std::vector<float> x3 = back_project(fr.filled, 640, {kFx, kFy, kCx, kCy}, 1000.0, fr.choose);
    for (int64_t n : point_level_sizes(c)) {  // levels are prefixes of level 0
      std::vector<float> x4;
      for (int64_t p = 0; p < n; ++p) x4.insert(x4.end(), {x3[3 * p], x3[3 * p + 1], x3[3 * p + 2], 0.f});
      fr.xyz.push_back(x4);
    }
    return fr;
  }();
  return f;
}

// The reference stages, timed by Python once per run: "<stage> <seconds>" lines.
const std::map<std::string, double>& reference_times() {
  static std::map<std::string, double> t = [] {
    const std::string script = R"PY(
import sys, time, numpy as np, cv2
sys.path.insert(0, ".")
from weights_converter.reference import preprocess as PP
from scipy.spatial import cKDTree
raw = cv2.imread(sys.argv[1], cv2.IMREAD_UNCHANGED)
def best(f, n=3):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter(); r = f(); ts.append(time.perf_counter() - t0)
    return min(ts), r
t, filled = best(lambda: PP.fill_missing(raw, 1000.0).astype(np.uint16))
print("fill", t)
def normals_angles():
    n = PP.depth_normal(filled, 525.0, 525.0)
    return PP.scale_pseudo(PP.pseudo_nrm_angle(n))
t, _ = best(normals_angles)
print("normals_angles", t)
xyz = PP.dpt_2_pcld(filled.astype(np.float32) / 1000.0, np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]]))
choose = PP.sample_points((filled > 0).flatten(), 19200, np.random.RandomState(7))
cld = xyz.reshape(-1, 3)[choose].astype(np.float32)
for i, n in enumerate([19200, 4800, 1200, 300]):
    p = cld[:n]
    t, _ = best(lambda: cKDTree(p, leafsize=10).query(p, k=16, workers=2))
    print("knn%d" % i, t)
)PY";
    const std::string cmd = "/usr/bin/python3 -c '" + script + "' " + kFrame;
    std::map<std::string, double> out;
    FILE* p = popen(cmd.c_str(), "r");
    char name[64];
    double sec;
    while (p && std::fscanf(p, "%63s %lf", name, &sec) == 2) out[name] = sec;
    if (p) pclose(p);
    if (out.size() != 6) std::fprintf(stderr, "bench_preprocess: the Python reference timing failed\n");
    return out;
  }();
  return t;
}

void time_program(benchmark::State& state, Program& prog) {
  prog.run();
  for (auto _ : state) {
    prog.run();
    state.SetIterationTime(prog.profile().total_ms() / 1e3);
  }
}

void reference(benchmark::State& state, const std::string& stage) {
  const auto& t = reference_times();
  if (!t.count(stage)) {
    state.SkipWithError("reference timing unavailable");
    return;
  }
  for (auto _ : state) state.SetIterationTime(t.at(stage));
  state.SetLabel("python reference, best of 3");
}

void vk_normals_angles(benchmark::State& state) {
  Graph g(context(), "bench normals");
  const Tensor d = g.input("depth", {DType::F32, {480, 640}}), cam = g.input("camera", {DType::F32, {4}});
  const Tensor raw = g.add1(std::make_unique<DepthNormals>(NormalParams{}), {d, cam});
  const auto na = g.add(std::make_unique<NormalAngles>(), {raw});
  const auto img = g.add(std::make_unique<AngleImage>(), {na[1], na[2]});
  g.output("normals", na[0]);
  g.output("image", img[0]);
  auto prog = g.compile({.profile = true});
  prog->write_input("depth", frame().filled);
  prog->write_input("camera", camera_f32(kFx, kFy, kCx, kCy).data(), 16);
  time_program(state, *prog);
}

void cpu_fill(benchmark::State& state) {
  const cv::Mat img = cv::imread(kFrame, cv::IMREAD_UNCHANGED);
  const std::vector<uint16_t> raw(img.begin<uint16_t>(), img.end<uint16_t>());
  for (auto _ : state) benchmark::DoNotOptimize(fill_depth(raw, 480, 640, lm_config()));
  state.SetLabel("OpenCV, C++");
}

void vk_knn(benchmark::State& state, int level) {
  const std::vector<float>& p = frame().xyz[size_t(level)];
  const int64_t n = int64_t(p.size()) / 4;
  Graph g(context(), "bench knn");
  const Tensor x = g.input("xyz", {DType::F32, {n, 4}});
  g.output("nei", ops::knn(g, x, x, 16));
  auto prog = g.compile({.profile = true});
  prog->write_input("xyz", p);
  time_program(state, *prog);
  state.counters["Gdist/s"] = benchmark::Counter(double(n) * double(n) / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

void register_all() {
  benchmark::RegisterBenchmark("preprocess/fill_480x640/vkpose", cpu_fill)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("preprocess/fill_480x640/reference", [](benchmark::State& s) { reference(s, "fill"); })
      ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("preprocess/normals_angles_480x640/vkpose", vk_normals_angles)->UseManualTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("preprocess/normals_angles_480x640/reference", [](benchmark::State& s) { reference(s, "normals_angles"); })
      ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
  const int sizes[] = {19200, 4800, 1200, 300};
  for (int i = 0; i < 4; ++i) {
    const std::string shape = "knn16/level" + std::to_string(i) + "_" + std::to_string(sizes[i]);
    benchmark::RegisterBenchmark((shape + "/vkpose").c_str(), [i](benchmark::State& s) { vk_knn(s, i); })
        ->UseManualTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((shape + "/kdtree").c_str(),
                                 [i](benchmark::State& s) { reference(s, "knn" + std::to_string(i)); })
        ->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
  }
}

const int registered = (register_all(), 0);

}  // namespace
