#include "src/pipeline/pose_estimator.h"

#include "engine/error.h"
#include "models/swindepose.h"
#include "models/swindepose_dump.h"
#include "core/clock.h"

namespace vkpose {

struct PoseEstimator::Impl {
  Impl(Context& ctx, const ModelWeights& w, EstimatorOptions o) : weights(w), options(o) {
    // The first of the builds the precision allows that fits the device's memory budget (the
    // graph checks the budget before it allocates or compiles): Winograd's 4x larger UPerHead
    // weights where there is room, fp16 (direct convolutions: Winograd's weights stay f32) where
    // asked or needed.
    const std::vector<NetworkBuild> builds = candidate_builds(ctx.caps(), o.precision, w.path());
    for (size_t i = 0; i < builds.size(); ++i) {
      try {
        build(ctx, builds[i]);
        break;
      } catch (const OutOfDeviceMemory& e) {
        if (i + 1 == builds.size())
          throw OutOfDeviceMemory(e.vk_result(), "the model " + w.path() + " does not fit the device's memory budget in " +
                                      (builds[i].storage == DType::F16 ? "fp16" : "fp32") +
                                      ", even without Winograd convolutions: " + e.what());
      }
    }
  }

  void build(Context& ctx, NetworkBuild b) {
    graph = std::make_unique<Graph>(ctx, "swindepose");
    chosen = b;
    {
      TracePhase phase(ctx.trace(), "graph build");
      net = add_swindepose(*graph, weights,
                           {.replay_indices = options.replay_indices, .replay_angles = options.replay_angles,
                            .winograd = b.winograd, .storage = b.storage});
      dump = options.keep_intermediates ? add_dump_outputs(*graph, net, weights.config()) : std::vector<DumpEntry>{};
    }
    // compile() reads the weights from the file into their device buffers; then the file's
    // pages leave the process (a retry under a smaller budget reads them from the file again).
    program = graph->compile({.profile = options.profile});
    weights.release_tensor_pages();
  }

  void write_color(const ColorImage* img) {
    if (!weights.config().uses_color()) {
      if (img) throw Error("the model " + weights.path() + " sees the normal-angle image made from depth; it takes no colour image");
      return;
    }
    if (!img) throw Error("the model " + weights.path() + " was trained on colour images (image_modality rgb): give the colour image");
    color.assign(img->rgb.begin(), img->rgb.end());
    program->write_input(net.in.color, color);
  }

  void write_indices(const PointIndices* p) {
    if (!options.replay_indices) {
      if (p) throw Error("point indices to replay need EstimatorOptions::replay_indices");
      return;
    }
    const size_t levels = net.replay.nei.size();
    if (!p || p->nei.size() != levels || p->sub.size() != levels || p->interp.size() != levels)
      throw Error("replaying point indices needs the indices of all " + std::to_string(levels) + " levels");
    for (size_t i = 0; i < levels; ++i) {
      program->write_input(net.replay.nei[i], p->nei[i]);
      program->write_input(net.replay.sub[i], p->sub[i]);
      program->write_input(net.replay.interp[i], p->interp[i]);
    }
  }

  void write_angles(const std::vector<float>* angles) {
    if (!options.replay_angles) {
      if (angles) throw Error("an angle image to replay needs EstimatorOptions::replay_angles");
      return;
    }
    if (!angles) throw Error("replaying the angle image needs the angle image");
    program->write_input(net.replay.angle_image, *angles);
  }

  const ModelWeights& weights;
  std::unique_ptr<Graph> graph;
  NetworkBuild chosen;
  SwinDePoseGraph net;
  std::unique_ptr<Program> program;
  EstimatorOptions options;
  std::vector<DumpEntry> dump;
  std::vector<float> color;
  // The last frame's CPU results: its buffers are reused frame after frame, and intermediates()
  // reads them.
  PreparedFrame frame;
  std::vector<ObjectPose> poses;
};

PoseEstimator::PoseEstimator(Context& context, std::shared_ptr<const ModelWeights> weights, EstimatorOptions options)
    : weights_(std::move(weights)) {
  impl_ = std::make_unique<Impl>(context, *weights_, options);
}

PoseEstimator::~PoseEstimator() {
  if (!impl_) return;
  TracePhase phase(impl_->graph->context().trace(), "release (network: weights, activations, commands)");
  impl_.reset();
}

void PoseEstimator::prepare(const DepthImage& depth, const CameraIntrinsics& cam, double depth_scale_mm,
                            const std::vector<int32_t>* choose, PreparedFrame& f) const {
  prepare_frame(weights_->config(), impl_->options.seed, depth, cam, depth_scale_mm, choose, f);
}

HeadOutputs PoseEstimator::run_network(const PreparedFrame& f, const FrameInputs& in) {
  Impl& m = *impl_;
  const ModelConfig& c = weights_->config();
  const PreprocessInputs& graph_in = m.net.in;
  m.program->write_input(graph_in.depth, f.filled);
  const auto k = camera_f32(f.camera.fx, f.camera.fy, f.camera.cx, f.camera.cy);
  m.program->write_input(graph_in.camera, k.data(), sizeof k);
  m.program->write_input(graph_in.choose, f.choose);
  m.program->write_input(graph_in.xyz, f.xyz);
  m.write_color(in.color);
  m.write_indices(in.indices);
  m.write_angles(in.angles);
  m.program->run();
  HeadOutputs h;
  h.n_points = c.n_points, h.n_classes = c.n_classes, h.n_kps = c.n_kps;
  h.points = m.program->output_f32(m.net.out.xyz);
  h.seg_logits = m.program->output_f32(m.net.out.seg);
  h.ctr_ofs = m.program->output_f32(m.net.out.ctr);
  h.kp_ofs = m.program->output_f32(m.net.out.kp);
  return h;
}

std::vector<ObjectPose> PoseEstimator::recover(const HeadOutputs& h, PoseTimings* timings) const {
  return recover_frame(*weights_, h, timings);
}

FrameResult PoseEstimator::estimate(const DepthImage& depth, const CameraIntrinsics& cam, double depth_scale_mm,
                                    const FrameInputs& in) {
  Impl& m = *impl_;
  const auto start = Clock::now();
  PreparedFrame& f = m.frame;
  prepare(depth, cam, depth_scale_mm, in.choose, f);
  FrameResult r;
  r.valid_pixels = f.valid_pixels;
  r.times.fill_and_select = ms_since(start);

  const auto gpu = Clock::now();
  const HeadOutputs h = run_network(f, in);
  r.times.upload_run_readback = ms_since(gpu);
  add_gpu_stage_times(r.times);

  PoseTimings pt;
  r.poses = recover(h, &pt);
  r.times.voting = pt.voting_ms;
  r.times.fit = pt.fit_ms;
  r.times.total = ms_since(start);
  m.poses = r.poses;
  return r;
}

std::vector<TensorBlob> PoseEstimator::intermediates() const {
  const Impl& m = *impl_;
  if (!m.options.keep_intermediates) throw Error("intermediates() needs EstimatorOptions::keep_intermediates");
  const ModelConfig& c = weights_->config();
  // The CPU steps' results first, then the graph's, then the poses.
  std::vector<TensorBlob> out;
  std::vector<int32_t> filled(m.frame.filled.begin(), m.frame.filled.end());
  out.push_back(TensorBlob::i32("pre.depth_filled", {c.img_h, c.img_w}, filled));
  out.push_back(TensorBlob::i32("pre.choose", {1, 1, int64_t(m.frame.choose.size())}, m.frame.choose));
  for (TensorBlob& b : read_dump(*m.program, m.dump)) out.push_back(std::move(b));
  std::vector<float> poses;
  for (const ObjectPose& p : m.poses)
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) poses.push_back(float(p.R(i, j)));
      poses.push_back(float(p.t(i)));
    }
  out.push_back(TensorBlob::f32("post.poses", {int64_t(m.poses.size()), 3, 4}, poses));
  return out;
}

Profile PoseEstimator::profile() const { return impl_->program->profile(); }
uint32_t PoseEstimator::seed() const { return impl_->options.seed; }

void PoseEstimator::add_gpu_stage_times(StageTimes& times) const {
  vkpose::add_gpu_stage_times(*impl_->program, impl_->net.stages, times);
}

const MemoryPlanStats& PoseEstimator::memory() const { return impl_->program->memory(); }
bool PoseEstimator::uses_winograd() const { return impl_->chosen.winograd; }

NetworkPrecision PoseEstimator::precision() const {
  return impl_->chosen.storage == DType::F16 ? NetworkPrecision::F16 : NetworkPrecision::F32;
}

}  // namespace vkpose
