// RandLA-Net (fc0, encoder, decoder) and the three heads at LineMod size (N = 19200), on the
// golden LineMod weights and neighbourhoods, timed per stage with GPU timestamps; and the same
// stages of the PyTorch reference (weights_converter/reference/model.py, 2 threads like
// lavapipe) in the same run, through a /usr/bin/python3 child process.
//
// VKPOSE_BENCH_PROFILE=1 prints the per-op GPU profile of the last run.
// The golden set comes from the golden.lm CTest fixture: $VKPOSE_GOLDEN_LM_DIR, by default
// build/golden/lm under the current directory.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <unistd.h>

#include "engine/device.h"
#include "engine/graph.h"
#include "models/heads.h"
#include "models/randla_net.h"
#include "models/format/tensor_file.h"

namespace {

using namespace vkpose;

Context& context() {
  static Context ctx;
  return ctx;
}

std::string golden_dir() {
  const char* env = std::getenv("VKPOSE_GOLDEN_LM_DIR");
  return env ? env : "build/golden/lm";
}

std::string repo_root() { return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path().string(); }

// [1, C, N] golden layout -> [N, C]
std::vector<float> channels_last(const FileTensor& t) {
  const int64_t c = t.shape.at(1), n = t.numel() / c;
  const std::vector<float> v = t.to_f32();
  std::vector<float> out(v.size());
  for (int64_t i = 0; i < c; ++i)
    for (int64_t j = 0; j < n; ++j) out[j * c + i] = v[i * n + j];
  return out;
}

enum class Part { Randla, Heads };

// The part's program on the golden inputs (the heads are fed the golden fused features).
struct PartProgram {
  std::unique_ptr<Program> program;
  static PartProgram build(Part part) {
    const std::string dir = golden_dir();
    const ModelWeights w = ModelWeights::load(dir + "/model.vkpw");
    auto gold = TensorFile::open(dir + "/golden.safetensors");
    const int64_t n = gold->get("pre.cld_angle_nrm").shape.at(2);
    Graph g(context(), part == Part::Randla ? "bench randla" : "bench heads");
    std::vector<std::pair<std::string, std::vector<float>>> f32_inputs;
    std::vector<std::pair<std::string, std::vector<int32_t>>> i32_inputs;
    if (part == Part::Randla) {
      Tensor cld = g.input("cld", {DType::F32, {n, w.config().randla_in_c}});
      f32_inputs.push_back({"cld", channels_last(gold->get("pre.cld_angle_nrm"))});
      std::vector<PointLevel> levels(w.config().randla_d_out.size());
      for (size_t i = 0; i < levels.size(); ++i) {
        const auto in = [&](const std::string& base, DType dt) {
          const std::string name = base + std::to_string(i);
          const FileTensor& t = gold->get(name);
          if (dt == DType::F32) f32_inputs.push_back({name, t.to_f32()});
          else i32_inputs.push_back({name, t.to_i32()});
          return g.input(name, {dt, Shape(t.shape.begin() + 1, t.shape.end())});
        };
        levels[i] = {in("pre.cld_xyz", DType::F32), in("pre.cld_nei_idx", DType::I32),
                     in("pre.cld_sub_idx", DType::I32), in("pre.cld_interp_idx", DType::I32)};
      }
      g.output("features", add_randla_net(g, w, cld, levels).features());
    } else {
      Tensor fused = g.input("fused", {DType::F32, {n, w.config().fused_dim()}});
      f32_inputs.push_back({"fused", channels_last(gold->get("net.fuse.rgbd_emb"))});
      HeadTensors h = add_heads(g, w, fused);
      g.output("seg", h.seg);
      g.output("ctr", h.ctr);
      g.output("kp", h.kp);
    }
    PartProgram p{g.compile({.profile = true})};
    for (auto& [name, v] : f32_inputs) p.program->write_input(name, v);
    for (auto& [name, v] : i32_inputs) p.program->write_input(name, v);
    p.program->run();  // warm-up: pipeline compilation
    return p;
  }
};

// Useful FLOPs of a part (as the dispatches declare them), shared with the PyTorch rows.
std::map<Part, double>& part_flops() {
  static std::map<Part, double> f;
  return f;
}

void set_stage_counters(benchmark::State& state, const std::map<std::string, double>& ms, int iterations) {
  for (const auto& [stage, total] : ms) state.counters[stage + "_ms"] = total / iterations;
}

void vk_part(benchmark::State& state, Part part) {
  PartProgram p;
  try {
    p = PartProgram::build(part);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  std::map<std::string, double> stage_ms;
  double flops = 0;
  int iterations = 0;
  for (auto _ : state) {
    p.program->run();
    const Profile prof = p.program->profile();
    state.SetIterationTime(prof.total_ms() / 1e3);
    flops = 0;
    for (const ProfileRow& r : prof.by_scope()) stage_ms[r.key] += r.ms, flops += r.flops;
    ++iterations;
  }
  part_flops()[part] = flops;
  if (std::getenv("VKPOSE_BENCH_PROFILE")) std::printf("%s\n", p.program->profile().table().c_str());
  set_stage_counters(state, stage_ms, iterations);
  state.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["dispatches"] = double(p.program->dispatch_count());
}

// The reference's stages, timed by the child: prints "<stage> <ms>" per stage (median of reps).
const char* kTorchScript = R"PY(
import json, statistics, sys, time
import torch
sys.path.insert(0, sys.argv[1])
from weights_converter.reference.model import SwinDePose, random_sample, nearest_interpolation
from weights_converter import vkpw
torch.set_num_threads(2)
d, part, reps = sys.argv[2], sys.argv[3], int(sys.argv[4])
with open(d + "/model.vkpw", "rb") as f:
    header, _ = vkpw.read_header(f.read(1 << 24), d + "/model.vkpw")
cfg = json.loads(header["__metadata__"]["vkpose.config"])
ck = torch.load(d + "/model.pth.tar", map_location="cpu")
m = SwinDePose(cfg).eval()
m.load_state_dict({k[7:] if k.startswith("module.") else k: v for k, v in ck["model_state"].items()})
g, _ = vkpw.load(d + "/golden.safetensors", check_alignment=False)
x = {k[4:]: torch.from_numpy(v) for k, v in g.items() if k.startswith("pre.cld")}
x = {k: (v.long() if v.dtype == torch.int32 else v) for k, v in x.items()}
fused = torch.from_numpy(g["net.fuse.rgbd_emb"])
times = {}
def stage(name, fn):
    t = time.perf_counter(); r = fn(); times.setdefault(name, []).append((time.perf_counter() - t) * 1e3); return r
def randla():
    p = stage("randla.fc0", lambda: m.rndla_pre_stages(x["cld_angle_nrm"]).unsqueeze(3))
    skips, nl = [], len(m.rndla_ds_stages)
    for i in range(nl):
        def enc(p=p, i=i):
            e = m.rndla_ds_stages[i](p, x["cld_xyz%d" % i], x["cld_nei_idx%d" % i])
            return e, random_sample(e, x["cld_sub_idx%d" % i])
        e, p = stage("randla.enc%d" % i, enc)
        if i == 0: skips.append(e)
        skips.append(p)
    for j in range(nl):
        u = lambda p=p, j=j: nearest_interpolation(p, x["cld_interp_idx%d" % (nl - j - 1)])
        p = stage("randla.dec%d" % j, lambda u=u, j=j: m.rndla_up_stages[j](torch.cat([skips[-j - 2], u()], dim=1)))
def heads():
    for h in ("rgbd_seg_layer", "ctr_ofst_layer", "kp_ofst_layer"):
        stage("head." + h, lambda h=h: getattr(m, h)(fused))
with torch.no_grad():
    for r in range(reps + 1):
        (randla if part == "randla" else heads)()
        if r == 0: times.clear()  # warm-up
for k, v in times.items(): print(k, statistics.median(v))
)PY";

void torch_part(benchmark::State& state, Part part) {
  if (!part_flops().count(part)) {
    state.SkipWithError("run the /vkpose benchmark of this part first (its FLOPs are shared)");
    return;
  }
  const int reps = 3;
  std::map<std::string, double> stage_ms;
  for (auto _ : state) {
    const std::string script = "/tmp/vkpose_bench_randla_" + std::to_string(::getpid()) + ".py";
    if (FILE* f = std::fopen(script.c_str(), "w")) {
      std::fputs(kTorchScript, f);
      std::fclose(f);
    }
    const std::string cmd = "/usr/bin/python3 " + script + " " + repo_root() + " " + golden_dir() + " " +
                            (part == Part::Randla ? "randla" : "heads") + " " + std::to_string(reps);
    FILE* pipe = ::popen(cmd.c_str(), "r");
    char line[256];
    double total = 0;
    while (pipe && std::fgets(line, sizeof line, pipe)) {
      char name[128];
      double ms;
      if (std::sscanf(line, "%127s %lf", name, &ms) == 2) stage_ms[name] = ms, total += ms;
    }
    const int rc = pipe ? ::pclose(pipe) : -1;
    std::remove(script.c_str());
    if (rc != 0 || total == 0) {
      state.SkipWithError(("the PyTorch reference failed: " + cmd).c_str());
      return;
    }
    state.SetIterationTime(total / 1e3);
  }
  set_stage_counters(state, stage_ms, 1);
  state.counters["GFLOP/s"] =
      benchmark::Counter(part_flops()[part] / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel("torch, 2 threads, median of " + std::to_string(reps));
}

}  // namespace

BENCHMARK_CAPTURE(vk_part, randla_encoder_decoder_N19200/vkpose, Part::Randla)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(torch_part, randla_encoder_decoder_N19200/pytorch, Part::Randla)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(vk_part, heads_N19200/vkpose, Part::Heads)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(torch_part, heads_N19200/pytorch, Part::Heads)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
