#include "engine/tuning.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>

#include "core/error.h"
#include "engine/graph.h"
#include "engine/half.h"
#include "engine/ops/read_path.h"
#include "engine/shader_build.h"
#include "engine/vector_width.h"

namespace vkpose {
namespace {

// A recorded GEMM replayed on flat operands of the sizes its geometry reads and writes.
int64_t a_elements(const GemmKernel& k) {
  const int64_t stride = k.a_row_stride ? k.a_row_stride : k.cin;
  return (k.batch - 1) * k.a_batch_stride + k.h * k.w * stride + k.a_offset;
}
int64_t b_elements(const GemmKernel& k) { return (k.batch - 1) * k.b_batch_stride + k.K * k.N; }
int64_t c_elements(const GemmKernel& k) { return (k.batch - 1) * k.c_batch_stride + k.M * k.N; }

class GemmProbe : public Op {
 public:
  explicit GemmProbe(const GemmKernel& k) : k_(k) {}
  std::string kind() const override { return "gemm"; }
  std::vector<TensorDesc> infer(const std::vector<TensorDesc>&) const override { return {{k_.c_type, {c_elements(k_)}}}; }
  void record(RecordContext& ctx) const override {
    GemmKernel k = k_;
    k.a = ctx.in[0], k.b = ctx.in[1], k.c = ctx.out[0];
    record_gemm_kernel(ctx, k);
  }

 private:
  GemmKernel k_;
};

std::vector<uint8_t> random_bytes(const TensorDesc& d, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> v(size_t(d.numel()));
  for (float& x : v) x = u(rng);
  if (d.dtype == DType::F16) {
    const std::vector<uint16_t> h = to_half(v);
    return {reinterpret_cast<const uint8_t*>(h.data()), reinterpret_cast<const uint8_t*>(h.data() + h.size())};
  }
  return {reinterpret_cast<const uint8_t*>(v.data()), reinterpret_cast<const uint8_t*>(v.data() + v.size())};
}

// One problem's graph: inputs of these descs (random values) and what it computes from them.
struct Probe {
  std::vector<TensorDesc> inputs;
  std::vector<std::vector<uint8_t>> data;
  std::function<Tensor(Graph&, const std::vector<Tensor>&)> build;
};

// Median wall time of a run of the probe's program under the context's current preferences; a
// candidate whose first timed run takes longer than `give_up_ms` is not run again (on a big shape
// a bad tile takes seconds a run) and counts at that time. (The warm-up run is not a measure:
// lavapipe compiles a shader when it first runs.)
double time_probe(Context& ctx, const Probe& p, int repetitions, double give_up_ms) {
  Graph g(ctx, "tune");
  std::vector<Tensor> in;
  for (size_t i = 0; i < p.inputs.size(); ++i) in.push_back(g.input("in" + std::to_string(i), p.inputs[i]));
  g.output("out", p.build(g, in));
  auto program = g.compile();
  for (size_t i = 0; i < in.size(); ++i) program->write_input(in[i], p.data[i].data(), p.data[i].size());
  program->run();  // warm-up: first touches of the memory, lazily compiled code
  std::vector<double> ms;
  for (int r = 0; r < std::max(1, repetitions); ++r) {
    const auto start = std::chrono::steady_clock::now();
    program->run();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (ms[0] > give_up_ms) return ms[0];
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

std::string gemm_shape_name(const GemmShape& s) {
  std::string out = "gemm " + std::to_string(s.M) + "x" + std::to_string(s.N) + "x" + std::to_string(s.K);
  if (s.taps > 1) out += " taps " + std::to_string(s.taps);
  if (s.batch > 1) out += " batch " + std::to_string(s.batch);
  return out;
}

const char* read_path_name(ReadPath r) { return r == ReadPath::Texel ? "texel" : "storage"; }

std::string gemm_choice_name(const GemmTiling& t, ReadPath r) { return t.str() + " " + read_path_name(r); }

const char* attention_choice_name(AttentionQueries q) { return q == AttentionQueries::One ? "one query" : "window row"; }

// A candidate: what it sets in the preferences, and its name.
struct Candidate {
  std::function<void(KernelPreferences&)> set;
  std::string name;
};

// The problems of the direct convolutions that a tuning may put in place of Winograd ones: they
// have GEMMs of their own, which the build did not record.
TunableProblems with_direct_alternatives(Context& ctx, const TunableProblems& problems) {
  TunableProblems all = problems;
  const DeviceCaps base = ctx.caps();
  try {
    for (const auto& [shape, c] : problems.conv3x3) {
      DeviceCaps direct = base;
      direct.preferences.conv3x3_winograd[shape] = false;
      ctx.narrow_caps(direct);
      ProblemCollection collection(ctx);
      Graph g(ctx, "direct alternative");
      Tensor x = g.input("x", c.x);
      const std::vector<float> zeros(size_t(9 * shape.cin * shape.cout), 0.f);
      g.output("y", ops::conv3x3_winograd(g, x, zeros, {}, c.epilogue, "direct"));
      g.compile();  // records, so the GEMM is noted
      all.gemm.insert(collection.problems().gemm.begin(), collection.problems().gemm.end());
    }
  } catch (...) {
    ctx.narrow_caps(base);
    throw;
  }
  ctx.narrow_caps(base);
  return all;
}

}  // namespace

TuningKey tuning_key(const DeviceCaps& caps, const std::string& precision) {
  return {caps.name, caps.vendor_id, caps.device_id, caps.driver_version_string(), lavapipe_vector_width(caps.name),
          shader_build_hash(), caps.profile, precision};
}

LoadedTuning load_tuning_for(const DeviceCaps& caps, const std::string& precision, const std::string& path) {
  LoadedTuning t = load_tuning(path, tuning_key(caps, precision));
  if (t.status != LoadedTuning::Status::Used) return t;
  std::string outside;  // the first choice that is not a candidate
  const std::vector<ReadPath> reads = read_path_candidates(caps);
  for (const auto& [shape, tile] : t.choices.gemm_tiles) {
    const std::vector<GemmTiling> tiles = gemm_tile_candidates(caps, shape);
    if (std::find(tiles.begin(), tiles.end(), tile) == tiles.end()) {
      outside = "GEMM tile " + tile.str() + " for " + gemm_shape_name(shape);
      break;
    }
  }
  for (const auto& [shape, read] : t.choices.gemm_read_paths)
    if (outside.empty() && std::find(reads.begin(), reads.end(), read) == reads.end())
      outside = std::string(read_path_name(read)) + " reads for " + gemm_shape_name(shape);
  if (!outside.empty()) {
    t.status = LoadedTuning::Status::Stale;
    t.warning = "the tuning file " + path + " chooses " + outside +
                ", not one of this build's candidates on this device (run `vkpose tune`); using the kernel rules";
    t.choices = {};
  }
  return t;
}

void apply_tuning(Context& ctx, const TunedChoices& choices) {
  DeviceCaps c = ctx.caps();
  choices.apply_to(c.preferences);
  ctx.narrow_caps(c);
}

ProblemCollection::ProblemCollection(Context& ctx) : ctx_(ctx) {
  DeviceCaps c = ctx.caps();
  c.preferences.problem_log = {&problems_.gemm, &problems_.attention, &problems_.conv3x3};
  ctx.narrow_caps(c);
}

ProblemCollection::~ProblemCollection() {
  DeviceCaps c = ctx_.caps();
  c.preferences.problem_log = {};
  ctx_.narrow_caps(c);
}

size_t tuned_shape_count(const TunableProblems& problems, const TunedChoices& choices) {
  size_t n = 0;
  for (const auto& [s, k] : problems.gemm) n += choices.gemm_tiles.count(s) || choices.gemm_read_paths.count(s);
  for (const auto& [s, a] : problems.attention) n += choices.attention_variants.count(s);
  for (const auto& [s, c] : problems.conv3x3) n += choices.conv3x3_winograd.count(s);
  return n;
}

TuneResult tune_problems(Context& ctx, const TunableProblems& recorded, const TuneLimits& limits,
                         const std::function<void(size_t, size_t)>& progress) {
  if (std::getenv("VKPOSE_GEMM_TILE")) throw Error("VKPOSE_GEMM_TILE forces every GEMM tile: unset it to tune");
  const TunableProblems problems = with_direct_alternatives(ctx, recorded);
  const DeviceCaps base = ctx.caps();
  auto limit = [&](std::vector<Candidate> c) {
    if (limits.max_candidates > 0 && c.size() > size_t(limits.max_candidates)) c.resize(size_t(limits.max_candidates));
    return c;
  };
  // Every problem's probe and candidates, the rule's choice first.
  struct Work {
    std::string shape;
    Probe probe;
    std::vector<Candidate> candidates;
    std::function<void(TunedChoices&, size_t)> keep;  // stores candidate i as the shape's choice
    // Candidates to time after the first ones, given the fastest of those (may be empty).
    std::function<std::vector<Candidate>(size_t)> follow_up;
    size_t follow_ups = 0;  // how many it returns
  };
  std::vector<Work> work;
  uint32_t seed = 1;
  const std::vector<ReadPath> reads = read_path_candidates(base);
  ReadPath rule_read = base.preferences.read_path;
  if (std::find(reads.begin(), reads.end(), rule_read) == reads.end()) rule_read = reads.front();
  for (const auto& [shape, k] : problems.gemm) {
    Work w{gemm_shape_name(shape), {}, {}, {}, {}, 0};
    w.probe.inputs = {{k.a_type, {a_elements(k)}}, {k.b_type, {b_elements(k)}}};
    w.probe.build = [k = k](Graph& g, const std::vector<Tensor>& in) { return g.add1(std::make_unique<GemmProbe>(k), in); };
    // Every tile on the rule's read path, then the other read paths on the fastest tile: each
    // candidate is one more pipeline to compile (on lavapipe most of the tuner's time).
    auto choices = std::make_shared<std::vector<std::pair<GemmTiling, ReadPath>>>();
    auto candidate = [s = shape](GemmTiling t, ReadPath r) {
      return Candidate{[s, t, r](KernelPreferences& p) { p.gemm_tiles[s] = t, p.gemm_read_paths[s] = r; },
                       gemm_choice_name(t, r)};
    };
    for (const GemmTiling& t : gemm_tile_candidates(base, shape)) {
      choices->emplace_back(t, rule_read);
      w.candidates.push_back(candidate(t, rule_read));
    }
    w.candidates = limit(std::move(w.candidates));
    choices->resize(w.candidates.size());
    w.follow_ups = reads.size() - 1;
    w.follow_up = [choices, candidate, reads, rule_read](size_t best) {
      std::vector<Candidate> more;
      const GemmTiling t = (*choices)[best].first;
      for (ReadPath r : reads)
        if (r != rule_read) choices->emplace_back(t, r), more.push_back(candidate(t, r));
      return more;
    };
    w.keep = [s = shape, choices](TunedChoices& c, size_t i) {
      c.gemm_tiles[s] = (*choices)[i].first, c.gemm_read_paths[s] = (*choices)[i].second;
    };
    work.push_back(std::move(w));
  }
  for (const auto& [shape, a] : problems.attention) {
    Work w{"attention " + std::to_string(shape.h) + "x" + std::to_string(shape.w) + "x" + std::to_string(shape.channels) +
               " heads " + std::to_string(shape.heads) + " window " + std::to_string(shape.window),
           {}, {}, {}, {}, 0};
    w.probe.inputs = a.inputs;
    const WindowAttentionParams params = a.params;
    w.probe.build = [params](Graph& g, const std::vector<Tensor>& in) {
      return g.add1(std::make_unique<WindowAttention>(params), in);
    };
    std::vector<AttentionQueries> choices = attention_query_candidates();
    std::stable_partition(choices.begin(), choices.end(),
                          [&](AttentionQueries q) { return q == base.preferences.attention_queries; });
    for (AttentionQueries q : choices)
      w.candidates.push_back({[s = shape, q](KernelPreferences& p) { p.attention_variants[s] = q; }, attention_choice_name(q)});
    w.candidates = limit(std::move(w.candidates));
    w.keep = [s = shape, choices](TunedChoices& c, size_t i) { c.attention_variants[s] = choices[i]; };
    work.push_back(std::move(w));
  }
  for (const auto& [shape, c] : problems.conv3x3) {
    Work w{"conv3x3 " + std::to_string(shape.h) + "x" + std::to_string(shape.w) + " " + std::to_string(shape.cin) +
               "->" + std::to_string(shape.cout),
           {}, {}, {}, {}, 0};
    w.probe.inputs = {c.x};
    std::mt19937 rng(seed++);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    auto weights = std::make_shared<std::vector<float>>(size_t(9 * shape.cin * shape.cout));
    for (float& v : *weights) v = u(rng);
    w.probe.build = [weights, e = c.epilogue](Graph& g, const std::vector<Tensor>& in) {
      return ops::conv3x3_winograd(g, in[0], *weights, {}, e, "tune");
    };
    const std::vector<bool> choices = conv3x3_winograd_candidates();  // Winograd, the build's ask, first
    for (bool winograd : choices)
      w.candidates.push_back({[s = shape, winograd](KernelPreferences& p) { p.conv3x3_winograd[s] = winograd; },
                              winograd ? "winograd" : "direct"});
    w.candidates = limit(std::move(w.candidates));
    w.keep = [s = shape, choices](TunedChoices& c, size_t i) { c.conv3x3_winograd[s] = choices[i]; };
    work.push_back(std::move(w));
  }
  size_t total = 0, done = 0;
  for (const Work& w : work) total += w.candidates.size() + w.follow_ups;

  TuneResult result;
  result.candidates = total;
  try {
    for (Work& w : work) {
      for (const TensorDesc& d : w.probe.inputs) w.probe.data.push_back(random_bytes(d, seed++));
      size_t best = 0;
      std::vector<double> ms;
      auto time_from = [&](size_t first) {
        for (size_t i = first; i < w.candidates.size(); ++i) {
          DeviceCaps caps = base;
          w.candidates[i].set(caps.preferences);
          ctx.narrow_caps(caps);
          // Three times the best so far: noise does not reach that, a losing tile on a big shape does.
          try {
            ms.push_back(time_probe(ctx, w.probe, limits.repetitions, ms.empty() ? INFINITY : 3 * ms[best]));
          } catch (const DeviceLost&) {
            throw;
          } catch (const Error& e) {
            if (i == 0) throw;  // the rule's choice: what every build without a tuning runs
            ms.push_back(INFINITY);
            result.failed.push_back(w.shape + ": " + w.candidates[i].name + ": " + e.what());
          }
          if (ms.back() < ms[best]) best = ms.size() - 1;
          if (progress) progress(++done, total);
        }
      };
      time_from(0);
      if (w.follow_up) {
        const size_t first = w.candidates.size();
        for (Candidate& c : w.follow_up(best)) w.candidates.push_back(std::move(c));
        time_from(first);
      }
      if (ms[best] > 0.9 * ms[0]) best = 0;  // TuneResult::choices
      if (best != 0) w.keep(result.choices, best);
      result.shapes.push_back({w.shape, w.candidates[0].name, w.candidates[best].name, ms[0], ms[best]});
      w.probe.data.clear();
    }
  } catch (...) {
    ctx.narrow_caps(base);
    throw;
  }
  ctx.narrow_caps(base);
  return result;
}

}  // namespace vkpose
