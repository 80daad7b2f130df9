#include "core/clock.h"
#include "src/pipeline/pose_estimator.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "core/error.h"
#include "models/swindepose.h"
#include "src/preprocess/back_projection.h"
#include "src/preprocess/depth_fill.h"
#include "src/preprocess/point_selection.h"

namespace vkpose {
namespace {


// [rows, C] -> [C, rows]
std::vector<float> channels_first(const std::vector<float>& v, int64_t c) {
  const int64_t rows = int64_t(v.size()) / c;
  std::vector<float> out(v.size());
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t k = 0; k < c; ++k) out[size_t(k * rows + r)] = v[size_t(r * c + k)];
  return out;
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// How a graph output becomes a golden tensor (PyTorch layout).
enum class Layout { Same, ChannelsFirst, AngleCodes, Keypoints };
struct DumpEntry {
  std::string golden, output;
  Layout layout;
  Shape golden_shape;
};

}  // namespace

// Before the hole filling, which would grow a few measurements into many: at least
// min_valid_points raw pixels must hold a depth in (0, fill_max_depth]. (The official loader
// counts the filled depth, spec §3.2; select_points repeats that check after filling.)
void check_depth_range(const DepthImage& depth, double depth_scale_mm, const ModelConfig& c) {
  const double max_units = c.fill_max_depth * 1000.0 / depth_scale_mm;
  int64_t measured = 0, in_range = 0;
  for (uint16_t d : depth.data) measured += d > 0, in_range += d > 0 && d <= max_units;
  if (in_range >= c.min_valid_points) return;
  std::ostringstream s;
  s << "the depth image has " << (in_range ? "only " + std::to_string(in_range) : std::string("no"))
    << " valid depth pixels in (0, " << c.fill_max_depth << " m] (" << measured << " non-zero at "
    << depth_scale_mm << " mm per unit); the model needs at least " << c.min_valid_points;
  throw Error(s.str());
}

std::string StageTimes::table() const {
  std::string out = windows == 1 ? "" : "network windows: " + std::to_string(windows) + " (GPU stages summed)\n";
  char line[128];
  auto row = [&](const char* name, double ms, const char* where) {
    std::snprintf(line, sizeof line, "%-34s %10.2f ms  %s\n", name, ms, where);
    out += line;
  };
  row("preprocessing: proposals, fill, sampling", fill_and_select, "CPU");
  row("preprocessing: normals, angles, KNN", preprocess, "GPU");
  row("image branch (Swin-T + UPerHead)", image_branch, "GPU");
  row("point branch (RandLA-Net)", point_branch, "GPU");
  row("fusion + heads", heads, "GPU");
  row("GPU submission, wall clock", upload_run_readback, "CPU+GPU");
  row("voting (MeanShift)", voting, "CPU");
  row("keypoint fit", fit, "CPU");
  row("hypotheses, ICP, verification", refine_verify, "CPU");
  row("total, wall clock", total, "");
  return out;
}

struct PoseEstimator::Impl {
  Impl(Context& ctx, const ModelWeights& w, int h, int wd, EstimatorOptions o)
      : weights(w), options(o), height(h), width(wd) {
    const ModelConfig& c = w.config();
    if (h != c.img_h || wd != c.img_w)
      throw Error("the depth image is " + std::to_string(wd) + "x" + std::to_string(h) + ", the model " + w.path() +
                  " takes " + std::to_string(c.img_w) + "x" + std::to_string(c.img_h) + " images");
    // The first of the builds the precision allows that fits the device's memory budget (the
    // graph checks the budget before it allocates or compiles): Winograd's 4x larger UPerHead
    // weights where there is room, fp16 (direct convolutions: Winograd's weights stay f32) where
    // asked or needed.
    const std::vector<NetworkBuild> builds = candidate_builds(ctx.caps(), o.precision, w.path());
    for (size_t i = 0; i < builds.size(); ++i) {
      try {
        build(ctx, c, builds[i]);
        break;
      } catch (const OutOfDeviceMemory& e) {
        if (i + 1 == builds.size())
          throw OutOfDeviceMemory(e.vk_result(), "the model " + w.path() + " does not fit the device's memory budget in " +
                                      (builds[i].storage == DType::F16 ? "fp16" : "fp32") +
                                      ", even without Winograd convolutions: " + e.what());
      }
    }
  }

  void build(Context& ctx, const ModelConfig& c, NetworkBuild b) {
    graph = std::make_unique<Graph>(ctx, "swindepose");
    dump.clear();
    chosen = b;
    net = add_swindepose(*graph, weights,
                         {.replay_indices = options.replay_indices, .winograd = b.winograd, .storage = b.storage});
    graph->output("xyz0", net.pre.levels[0].xyz);
    graph->output("seg", net.heads.seg);
    graph->output("ctr", net.heads.ctr);
    graph->output("kp", net.heads.kp);
    if (options.keep_intermediates) add_dump_outputs(c);
    // The graph holds its own copies of the weights now: the file's pages go before the upload
    // (a retry under a smaller budget reads them from the file again).
    weights.release_tensor_pages();
    program = graph->compile({.profile = options.profile});
  }

  void add_dump_outputs(const ModelConfig& c) {
    auto out = [&](const std::string& golden, Tensor t, Layout layout, Shape shape) {
      const std::string name = "dump:" + golden;
      graph->output(name, t);
      dump.push_back({golden, name, layout, std::move(shape)});
    };
    const int64_t H = height, W = width, N = c.n_points;
    out("pre.normals", net.pre.normals, Layout::Same, {H, W, 3});
    out("pre.angles_deg", net.pre.angles_deg, Layout::Same, {H, W, 3});
    out("pre.nrm_angles", net.pre.image, Layout::AngleCodes, {1, 3, H, W});
    out("pre.cld_angle_nrm", net.pre.cld, Layout::ChannelsFirst, {1, 9, N});
    for (size_t i = 0; i < net.pre.levels.size(); ++i) {
      const PointLevel& l = net.pre.levels[i];
      const std::string s = std::to_string(i);
      auto rows = [&](Tensor t) { Shape sh = graph->desc(t).shape; sh.insert(sh.begin(), 1); return sh; };
      out("pre.cld_xyz" + s, l.xyz, Layout::Same, rows(l.xyz));
      out("pre.cld_nei_idx" + s, l.nei, Layout::Same, rows(l.nei));
      out("pre.cld_sub_idx" + s, l.sub, Layout::Same, rows(l.sub));
      out("pre.cld_interp_idx" + s, l.interp, Layout::Same, rows(l.interp));
    }
    auto chw = [&](Tensor t) {  // [h, w, C] -> [1, C, h, w]
      const Shape& s = graph->desc(t).shape;
      return Shape{1, s[2], s[0], s[1]};
    };
    out("net.swin.patch_embed", net.image.swin.patch_embed, Layout::ChannelsFirst, chw(net.image.swin.patch_embed));
    for (size_t i = 0; i < net.image.swin.stages.size(); ++i)
      out("net.swin.out" + std::to_string(i), net.image.swin.stages[i], Layout::ChannelsFirst, chw(net.image.swin.stages[i]));
    out("net.uper.psp_out", net.image.uper.psp, Layout::ChannelsFirst, chw(net.image.uper.psp));
    out("net.uper.out", net.image.uper.out, Layout::ChannelsFirst, chw(net.image.uper.out));
    auto cn = [&](Tensor t, bool trailing_one) {  // [n, C] -> [1, C, n(, 1)]
      const Shape& s = graph->desc(t).shape;
      return trailing_one ? Shape{1, s[1], s[0], 1} : Shape{1, s[1], s[0]};
    };
    out("net.img.nrm_emb_c", net.image.point_features, Layout::ChannelsFirst, cn(net.image.point_features, false));
    out("net.rndla.fc0", net.points.fc0, Layout::ChannelsFirst, cn(net.points.fc0, true));
    for (size_t i = 0; i < net.points.enc.size(); ++i) {
      out("net.rndla.enc" + std::to_string(i), net.points.enc[i], Layout::ChannelsFirst, cn(net.points.enc[i], true));
      out("net.rndla.pool" + std::to_string(i), net.points.pool[i], Layout::ChannelsFirst, cn(net.points.pool[i], true));
    }
    for (size_t j = 0; j < net.points.dec.size(); ++j)
      out("net.rndla.dec" + std::to_string(j), net.points.dec[j], Layout::ChannelsFirst,
          cn(net.points.dec[j], j + 1 < net.points.dec.size()));
    out("net.fuse.rgbd_emb", net.fused, Layout::ChannelsFirst, cn(net.fused, false));
    out("net.head.pred_rgbd_segs", net.heads.seg, Layout::ChannelsFirst, cn(net.heads.seg, false));
    out("net.head.pred_ctr_ofs", net.heads.ctr, Layout::Same, {1, 1, N, 3});
    out("net.head.pred_kp_ofs", net.heads.kp, Layout::Keypoints, {1, c.n_kps, N, 3});
  }

  void write_color(const ColorImage* img) {
    const ModelConfig& c = weights.config();
    if (!c.uses_color()) {
      if (img) throw Error("the model " + weights.path() + " sees the normal-angle image made from depth; it takes no colour image");
      return;
    }
    if (!img) throw Error("the model " + weights.path() + " was trained on colour images (image_modality rgb): give the colour image");
    if (img->width != width || img->height != height)
      throw Error("the colour image is " + std::to_string(img->width) + "x" + std::to_string(img->height) +
                  ", the depth image " + std::to_string(width) + "x" + std::to_string(height));
    color.assign(img->rgb.begin(), img->rgb.end());
    program->write_input("color", color);
  }

  void write_indices(const PointIndices* p) {
    if (!options.replay_indices) {
      if (p) throw Error("point indices to replay need EstimatorOptions::replay_indices");
      return;
    }
    if (!p || p->nei.size() != net.levels.size() || p->sub.size() != net.levels.size() || p->interp.size() != net.levels.size())
      throw Error("replaying point indices needs the indices of all " + std::to_string(net.levels.size()) + " levels");
    for (size_t i = 0; i < net.levels.size(); ++i) {
      const std::string s = std::to_string(i);
      program->write_input("replay.nei" + s, p->nei[i]);
      program->write_input("replay.sub" + s, p->sub[i]);
      program->write_input("replay.interp" + s, p->interp[i]);
    }
  }

  const ModelWeights& weights;
  std::unique_ptr<Graph> graph;
  NetworkBuild chosen;
  SwinDePoseGraph net;
  std::unique_ptr<Program> program;
  EstimatorOptions options;
  int height, width;
  std::vector<DumpEntry> dump;
  std::vector<float> color;
  // The last frame's CPU results: its buffers are reused frame after frame, and intermediates()
  // reads them.
  PreparedFrame frame;
  std::vector<ObjectPose> poses;
};

PoseEstimator::PoseEstimator(Context& context, std::shared_ptr<const ModelWeights> weights, int height, int width,
                             EstimatorOptions options)
    : weights_(std::move(weights)) {
  const ModelConfig& c = weights_->config();
  if (height != c.img_h || width != c.img_w)
    throw Error("the depth image is " + std::to_string(width) + "x" + std::to_string(height) + ", the model '" + c.name +
                "' takes " + std::to_string(c.img_w) + "x" + std::to_string(c.img_h) + " depth images");
  impl_ = std::make_unique<Impl>(context, *weights_, height, width, options);
}

PoseEstimator::~PoseEstimator() = default;

namespace {

void check_frame(const DepthImage& depth, const CameraIntrinsics& cam, int width, int height) {
  if (depth.width != width || depth.height != height)
    throw Error("depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                ", the estimator was built for " + std::to_string(width) + "x" + std::to_string(height));
  if (int64_t(depth.data.size()) != int64_t(depth.width) * depth.height) throw Error("depth image data has the wrong size");
  validate_intrinsics(cam, "camera");
  if ((cam.width && cam.width != depth.width) || (cam.height && cam.height != depth.height))
    throw Error("camera is for " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " images, the depth image is " +
                std::to_string(depth.width) + "x" + std::to_string(depth.height));
}

// The filled depth in the model's own unit (LineMod: mm); only a depth in another unit is copied
// (into `rescaled`, reused).
std::vector<float> filled_depth(const DepthImage& depth, double depth_scale_mm, const ModelConfig& c,
                                std::vector<uint16_t>& rescaled) {
  if (!(depth_scale_mm > 0) || !std::isfinite(depth_scale_mm)) throw Error("the depth scale must be a positive number");
  check_depth_range(depth, depth_scale_mm, c);
  const double factor = depth_scale_mm / (c.depth_to_m * 1000.0);
  if (std::abs(factor - 1.0) <= 1e-12) return fill_depth(depth.data, depth.height, depth.width, c);
  rescaled.resize(depth.data.size());
  for (size_t i = 0; i < depth.data.size(); ++i)
    rescaled[i] = uint16_t(std::min(65535.0, std::round(depth.data[i] * factor)));
  return fill_depth(rescaled, depth.height, depth.width, c);
}

}  // namespace

void PoseEstimator::prepare(const DepthImage& depth, const CameraIntrinsics& cam, double depth_scale_mm,
                            const std::vector<int32_t>* choose, PreparedFrame& f) const {
  const Impl& m = *impl_;
  const ModelConfig& c = weights_->config();
  const auto start = Clock::now();
  check_frame(depth, cam, m.width, m.height);
  f.camera = cam;
  f.filled = filled_depth(depth, depth_scale_mm, c, f.rescaled);
  f.valid_pixels = 0;
  for (float d : f.filled) f.valid_pixels += d > 0;
  if (f.valid_pixels == 0) throw Error("the depth image has no valid depth (all pixels are 0 after hole filling)");
  if (choose) {  // a replayed point selection (parity runs) instead of the seeded one
    if (int64_t(choose->size()) != c.n_points)
      throw Error("the point selection has " + std::to_string(choose->size()) + " indices, the model samples " +
                  std::to_string(c.n_points) + " points");
    for (int32_t p : *choose)
      if (p < 0 || int64_t(p) >= int64_t(m.width) * m.height)
        throw Error("the point selection holds pixel index " + std::to_string(p) + ", outside the " +
                    std::to_string(m.width) + "x" + std::to_string(m.height) + " image");
    f.choose.assign(choose->begin(), choose->end());
  } else {
    f.choose = select_points(f.filled, c.n_points, m.options.seed, c.min_valid_points);
  }
  back_project(f.filled, m.width, {cam.fx, cam.fy, cam.cx, cam.cy}, raw_units_per_metre(c), f.choose, f.xyz);
  f.ms = ms_since(start);
}

HeadOutputs PoseEstimator::run_network(const PreparedFrame& f, const FrameInputs& in) {
  Impl& m = *impl_;
  const ModelConfig& c = weights_->config();
  m.program->write_input("depth", f.filled);
  const auto k = camera_f32(f.camera.fx, f.camera.fy, f.camera.cx, f.camera.cy);
  m.program->write_input("camera", k.data(), sizeof k);
  m.program->write_input("choose", f.choose);
  m.program->write_input("xyz", f.xyz);
  m.write_color(in.color);
  m.write_indices(in.indices);
  m.program->run();
  HeadOutputs h;
  h.n_points = c.n_points, h.n_classes = c.n_classes, h.n_kps = c.n_kps;
  h.points = m.program->output_f32("xyz0");
  h.seg_logits = m.program->output_f32("seg");
  h.ctr_ofs = m.program->output_f32("ctr");
  h.kp_ofs = m.program->output_f32("kp");
  return h;
}

PoseOptions recovery_options(const ModelConfig& c) {
  PoseOptions po;
  po.bandwidth = float(c.meanshift_bw);
  po.max_iter = c.meanshift_max_iter;
  po.multi_object = c.dataset == "ycb";
  return po;
}

std::vector<ObjectPose> PoseEstimator::recover(const HeadOutputs& h, PoseTimings* timings) const {
  PoseOptions po = recovery_options(weights_->config());
  po.timings = timings;
  return recover_poses(h, weights_->objects(), po);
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
  std::vector<TensorBlob> out;
  std::vector<int32_t> filled(m.frame.filled.begin(), m.frame.filled.end());
  out.push_back(TensorBlob::i32("pre.depth_filled", {m.height, m.width}, filled));
  out.push_back(TensorBlob::i32("pre.choose", {1, 1, int64_t(m.frame.choose.size())}, m.frame.choose));
  for (const DumpEntry& e : m.dump) {
    const TensorDesc& d = m.program->output_desc(e.output);
    if (d.dtype == DType::I32) {
      std::vector<int32_t> v(size_t(d.numel()));
      m.program->read_output(e.output, v.data(), v.size() * 4);
      out.push_back(TensorBlob::i32(e.golden, e.golden_shape, v));
      continue;
    }
    std::vector<float> v = m.program->output_f32(e.output);
    switch (e.layout) {
      case Layout::Same: break;
      case Layout::ChannelsFirst: v = channels_first(v, d.dim(-1)); break;
      case Layout::AngleCodes: {
        std::vector<float> cf = channels_first(v, 3);
        std::vector<uint8_t> codes(cf.size());
        for (size_t i = 0; i < cf.size(); ++i) codes[i] = uint8_t(cf[i]);
        out.push_back(TensorBlob::u8(e.golden, e.golden_shape, codes));
        continue;
      }
      case Layout::Keypoints: {  // [N, kps * 3] -> [kps, N, 3]
        const int64_t n = d.dim(0), kps = d.dim(1) / 3;
        std::vector<float> t(v.size());
        for (int64_t i = 0; i < n; ++i)
          for (int64_t k = 0; k < kps; ++k)
            for (int x = 0; x < 3; ++x) t[size_t((k * n + i) * 3 + x)] = v[size_t(i * kps * 3 + k * 3 + x)];
        v = std::move(t);
        break;
      }
    }
    out.push_back(TensorBlob::f32(e.golden, e.golden_shape, v));
  }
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
  for (const DispatchTiming& d : impl_->program->profile().dispatches) {
    const std::string& s = d.scope;
    if (starts_with(s, "preprocess")) times.preprocess += d.ms;
    else if (starts_with(s, "swin") || starts_with(s, "uper") || starts_with(s, "image")) times.image_branch += d.ms;
    else if (starts_with(s, "randla")) times.point_branch += d.ms;
    else times.heads += d.ms;
  }
}
const MemoryPlanStats& PoseEstimator::memory() const { return impl_->program->memory(); }
bool PoseEstimator::uses_winograd() const { return impl_->chosen.winograd; }

NetworkPrecision PoseEstimator::precision() const {
  return impl_->chosen.storage == DType::F16 ? NetworkPrecision::F16 : NetworkPrecision::F32;
}

}  // namespace vkpose
