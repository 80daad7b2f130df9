// The image branch (Swin-T + UPerHead + sampling at 19200 points) at 480x640 with per-stage GPU
// timestamps, and the PyTorch reference's time for the same branch on the same machine, same
// thread count, in the same run (weights_converter/verification/bench_reference.py).
//   VKPOSE_BENCH_MODEL: directory with model.vkpw + model.pth.tar (default build/golden/lm,
//   made by `ctest -R golden.lm`).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "engine/device.h"
#include "engine/graph.h"
#include "models/image_branch.h"
#include "core/json.h"

namespace {

using namespace vkpose;

std::string model_dir() {
  const char* env = std::getenv("VKPOSE_BENCH_MODEL");
  return env ? env : "build/golden/lm";
}

Context& context() {
  static Context ctx;
  return ctx;
}

void print_profile(const Profile& p) {
  std::printf("\nimage branch per stage (GPU timestamps, last iteration):\n%s", p.table(true).c_str());
  std::printf("\nimage branch per op:\n%s", p.table(false).c_str());
}

void image_branch_vkpose(benchmark::State& state) {
  const std::string path = model_dir() + "/model.vkpw";
  if (!std::filesystem::exists(path)) return state.SkipWithError(("no " + path + " (run ctest -R golden.lm)").c_str());
  ModelWeights weights = ModelWeights::load(path);
  const int64_t H = 480, W = 640, N = 19200;
  Graph g(context(), "image branch");
  WeightTensors w(g, weights);
  Tensor image = g.input("angles", {DType::F32, {H, W, 3}});
  Tensor choose = g.input("choose", {DType::I32, {N}});
  g.output("features", add_image_branch(w, image, choose).point_features);
  auto prog = g.compile({.profile = true});
  std::mt19937 rng(0);
  std::vector<float> angles(size_t(H * W * 3));
  for (float& v : angles) v = float(rng() % 255);
  std::vector<int32_t> pixels(N);
  for (int32_t& p : pixels) p = int32_t(rng() % (H * W));
  prog->write_input("angles", angles);
  prog->write_input("choose", pixels);
  prog->run();  // warm-up: pipeline compilation
  double flops = 0;
  for (const auto& d : prog->profile().dispatches) flops += d.flops;
  for (auto _ : state) {
    prog->run();
    state.SetIterationTime(prog->profile().total_ms() / 1e3);
  }
  state.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ms"] = prog->profile().total_ms();
  state.counters["dispatches"] = double(prog->dispatch_count());
  state.counters["arena_MiB"] = double(prog->memory().arena_bytes) / (1 << 20);
  print_profile(prog->profile());
}

// The same branch in PyTorch (OpenBLAS, 2 threads: lavapipe's default thread count).
void image_branch_pytorch(benchmark::State& state) {
  const std::string ckpt = model_dir() + "/model.pth.tar";
  if (!std::filesystem::exists(ckpt)) return state.SkipWithError(("no " + ckpt).c_str());
  for (auto _ : state) {
    const std::string cmd = "/usr/bin/python3 weights_converter/verification/bench_reference.py " + ckpt + " --threads 2 --repeat 2";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[512];
    while (p && fgets(buf, sizeof buf, p)) out += buf;
    if (!p || pclose(p) != 0) return state.SkipWithError("bench_reference.py failed");
    Json j = Json::parse(out, "bench_reference.py");
    state.SetIterationTime(j.at("total").number() / 1e3);
    state.counters["swin_ms"] = j.at("swin").number();
    state.counters["uper_ms"] = j.at("uper").number();
    state.counters["sample_ms"] = j.at("sample").number();
    state.counters["ms"] = j.at("total").number();
    state.SetLabel("PyTorch, " + j.at("blas").string() + ", 2 threads");
  }
}

}  // namespace

BENCHMARK(image_branch_vkpose)->Name("image_branch/480x640/vkpose")->UseManualTime()->Iterations(2)->Unit(benchmark::kMillisecond);
BENCHMARK(image_branch_pytorch)->Name("image_branch/480x640/pytorch")->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);
