// vkpose::Estimator: the public face of PoseEstimator. Converts the caller's depth encoding to
// the model's uint16 unit and the internal poses to the public ones.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <sys/resource.h>

#include "core/clock.h"
#include "core/error.h"
#include "engine/error.h"
#include "src/api/estimator_impl.h"

namespace vkpose {
namespace {

// Row `r` of a caller's image with `stride` bytes between rows (0: packed).
template <class T>
const T* row(const T* data, int width, size_t stride, int r) {
  const size_t step = stride ? stride : size_t(width) * sizeof(T);
  return reinterpret_cast<const T*>(reinterpret_cast<const uint8_t*>(data) + step * size_t(r));
}

template <class T>
void check_view(const T* data, int width, int height, size_t stride, const char* what) {
  if (!data) throw Error(std::string(what) + ": no pixel data (null pointer)");
  if (width <= 0 || height <= 0 || int64_t(width) * height > (int64_t(1) << 28))
    throw Error(std::string(what) + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
                " is not a positive size below 2^28 pixels");
  if (stride && stride < size_t(width) * sizeof(T))
    throw Error(std::string(what) + ": row stride " + std::to_string(stride) + " bytes is less than a row of " +
                std::to_string(width) + " pixels");
}

}  // namespace

std::vector<uint16_t> packed_depth(const DepthU16& depth) {
  check_view(depth.data, depth.width, depth.height, depth.row_stride_bytes, "depth image");
  std::vector<uint16_t> out(size_t(depth.width) * depth.height);
  for (int r = 0; r < depth.height; ++r)
    std::memcpy(&out[size_t(r) * depth.width], row(depth.data, depth.width, depth.row_stride_bytes, r),
                size_t(depth.width) * 2);
  return out;
}

void check_color_view(const ColorRgb8& color) { check_view(color.data, color.width, color.height, 0, "colour image"); }

Precision parse_precision(const std::string& text, const std::string& what) {
  if (text == "auto") return Precision::Auto;
  if (text == "fp32") return Precision::FP32;
  if (text == "fp16") return Precision::FP16;
  throw Error(what + " '" + text + "': expected auto, fp32 or fp16");
}

NetworkPrecision network_precision(Precision p) {
  return p == Precision::FP16 ? NetworkPrecision::F16 : p == Precision::FP32 ? NetworkPrecision::F32 : NetworkPrecision::Auto;
}

ContextOptions context_options(const EstimatorSettings& s) {
  ContextOptions co = ContextOptions::from_environment();
  if (!s.device.empty()) co.device_selector = s.device;
  co.validation = co.validation || s.validation;
  if (s.device_memory_mib > (uint64_t(1) << 24))
    throw Error("device_memory_mib " + std::to_string(s.device_memory_mib) + ": at most 16777216 MiB (16 TiB)");
  if (s.device_memory_mib) co.memory_budget_bytes = s.device_memory_mib << 20;
  return co;
}

ModelSummary summary_of(const ModelWeights& w) {
  const ModelConfig& c = w.config();
  ModelSummary s;
  s.path = w.path(), s.config = c.name;
  s.input_width = c.img_w, s.input_height = c.img_h, s.points = c.n_points;
  s.depth_unit_mm = c.depth_to_m * 1000.0;
  s.color_input = c.uses_color();
  for (const ObjectInfo& o : w.objects()) s.objects.emplace_back(o.id, o.name);
  return s;
}

namespace {

StagePose rigid(const PoseStage& p) {
  StagePose out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.R[i][j] = p.R(i, j);
    out.t[i] = p.t(i);
  }
  out.found = p.found;
  return out;
}

}  // namespace

Pose to_public(const VerifiedPose& v, const FramePlan& plan, int frame_width, int frame_height) {
  const ObjectPose& p = v.pose;
  Pose out;
  out.id = p.object_id, out.name = p.name, out.found = p.found, out.reason = p.reason;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.R[i][j] = p.R(i, j);
    out.t[i] = p.t(i);
  }
  out.score = p.score, out.points = p.n_points, out.verified = v.verified;
  // The window in the caller's pixels (the search frame may be the frame rescaled).
  const double sx = double(frame_width) / std::max(1, plan.scene.width), sy = double(frame_height) / std::max(1, plan.scene.height);
  const auto& r = v.window_rect;
  out.window = {int(std::lround(r[0] * sx)), int(std::lround(r[1] * sy)), int(std::lround(r[2] * sx)), int(std::lround(r[3] * sy))};
  out.refinement = v.refinement;
  out.network = rigid(v.network), out.refined = rigid(v.refined), out.initial = rigid(v.initial);
  out.residual_m = v.residual_m, out.inlier_fraction = v.inlier_fraction;
  out.visible_fraction = v.agreement.visible_fraction;
  out.in_image_fraction = v.agreement.in_image_fraction;
  out.outline_fraction = v.agreement.outline_fraction;
  out.hypotheses = v.hypotheses;
  return out;
}

ObjectPose to_internal(const Pose& p) {
  ObjectPose out;
  out.object_id = p.id, out.name = p.name, out.found = p.found, out.reason = p.reason;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.R(i, j) = p.R[i][j];
    out.t(i) = p.t[i];
  }
  out.score = p.score, out.n_points = p.points;
  return out;
}

namespace {

FrameFit frame_fit(CameraFit f) {
  return f == CameraFit::Crop ? FrameFit::Crop : f == CameraFit::Resize ? FrameFit::Resize : FrameFit::Auto;
}

}  // namespace

LoadedTuning apply_tuning_file(Context& context, const EstimatorSettings& s) {
  if (!s.use_tuning) return {};
  LoadedTuning t = load_tuning_for(context.caps(), precision_name(network_precision(s.precision)),
                                   s.tuning_file.empty() ? default_tuning_path() : s.tuning_file);
  if (!t.warning.empty()) std::fprintf(stderr, "vkpose: warning: %s\n", t.warning.c_str());
  if (t.status == LoadedTuning::Status::Used) apply_tuning(context, t.choices);
  return t;
}

Estimator::Impl::Impl(const std::string& model_path, const EstimatorSettings& s) : profile(s.profile) {
  const PhaseClock load_clock;  // the model is read before the context (and its trace) exists
  weights = std::make_shared<const ModelWeights>(ModelWeights::load(model_path));
  const double load_ms = load_clock.wall_ms(), load_cpu_ms = load_clock.cpu_ms();
  context = std::make_unique<Context>(context_options(s));
  if (context->trace().enabled()) context->trace().add_phase("model file (read, parse, check)", load_ms, load_cpu_ms);
  EstimatorOptions eo;
  eo.seed = s.seed;
  eo.profile = s.profile;
  eo.precision = network_precision(s.precision);
  SearchSettings ss;
  ss.fit = frame_fit(s.fit);
  ss.crop_x = s.crop_x, ss.crop_y = s.crop_y;
  ss.refine = s.refine;
  ss.max_windows = s.max_windows;
  ss.yaw_hypotheses = s.yaw_hypotheses;
  {
    TracePhase phase(context->trace(), "pose search setup (object surfaces)");
    search = std::make_unique<PoseSearch>(*weights, ss);  // reads the surfaces before the network's build releases the file's pages
  }
  const LoadedTuning t = apply_tuning_file(*context, s);
  {
    ProblemCollection shapes(*context);
    estimator = std::make_unique<PoseEstimator>(*context, weights, eo);
    const size_t tunable = shapes.problems().size();
    using enum LoadedTuning::Status;
    tuning = t.status == Used ? t.path + ", " + std::to_string(tuned_shape_count(shapes.problems(), t.choices)) + " of " +
                                    std::to_string(tunable) + " shapes"
           : t.status == Stale   ? "none (rules; " + t.path + ": stale)"
           : t.status == Corrupt ? "none (rules; " + t.path + ": corrupt)"
                                 : "none (rules)";
  }
  summary = summary_of(*weights);
}

void Estimator::Impl::run_network(FramePlan& frame, std::vector<HeadOutputs>& outputs, double* gpu_ms) {
  if (device_failure_result != VK_SUCCESS)
    throw_vk_error(device_failure_result, "this estimator's device failed at an earlier frame (" + device_failure +
                                              "); create a new Estimator");
  try {
    search->run(*estimator, frame, outputs, gpu_ms);
  } catch (const DeviceError& e) {
    if (dynamic_cast<const DeviceLost*>(&e) || dynamic_cast<const DeviceTimeout*>(&e))
      device_failure = e.what(), device_failure_result = VkResult(e.vk_result());
    throw;
  }
}

void Estimator::Impl::check_color_given(bool given) const {
  const bool needed = weights->config().uses_color();
  if (needed && !given)
    throw Error("the model " + weights->path() + " was trained on colour images (image_modality rgb): give the colour image");
  if (!needed && given)
    throw Error("the model " + weights->path() + " sees the normal-angle image made from depth; it takes no colour image");
}

ColorImage color_image(const ColorRgb8& rgb, int width, int height) {
  check_color_view(rgb);
  if (rgb.width != width || rgb.height != height)
    throw Error("the colour image is " + std::to_string(rgb.width) + "x" + std::to_string(rgb.height) +
                ", the depth image " + std::to_string(width) + "x" + std::to_string(height) +
                ": give the colour image registered to the depth, of its size");
  return {width, height, std::vector<uint8_t>(rgb.data, rgb.data + size_t(width) * height * 3)};
}

std::vector<Pose> Estimator::Impl::run(const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm,
                                       const ColorImage* color, double convert_ms) {
  check_color_given(color != nullptr);
  const auto start = Clock::now();
  search->plan(*estimator, depth, camera, depth_scale_mm, color, plan);
  const double plan_ms = ms_since(start);
  double gpu_ms = 0;
  run_network(plan, heads, &gpu_ms);
  SearchTimes st;
  const std::vector<VerifiedPose> poses = search->finish(plan, heads, workers, &st);
  last_times = {};
  last_times.fill_and_select = plan_ms;
  last_times.upload_run_readback = gpu_ms;
  estimator->add_gpu_stage_times(last_times);
  last_times.voting = st.voting;
  last_times.refine_verify = st.refine_verify;
  last_times.windows = int(plan.windows.size());
  last_times.total = ms_since(start);
  last = {};
  last.valid_pixels = plan.windows.empty() ? 0 : plan.windows[0].prepared.valid_pixels;
  last.cpu_before_ms = convert_ms + plan_ms;
  last.gpu_ms = gpu_ms;
  last.cpu_after_ms = st.voting + st.refine_verify;
  last.total_ms = convert_ms + last_times.total;
  last.windows = int(plan.windows.size());
  std::vector<Pose> out;
  for (const VerifiedPose& p : poses) out.push_back(to_public(p, plan, depth.width, depth.height));
  return out;
}

Estimator::Estimator(const std::string& model_path, const EstimatorSettings& settings)
    : impl_(std::make_unique<Impl>(model_path, settings)) {}
Estimator::~Estimator() = default;
Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;

std::vector<Pose> Estimator::estimate(const DepthU16& depth, const Intrinsics& k, const ColorRgb8* color) {
  const auto start = Clock::now();
  const DepthImage input{depth.width, depth.height, packed_depth(depth)};
  const ColorImage rgb = color ? color_image(*color, depth.width, depth.height) : ColorImage{};
  return impl_->run(input, {k.fx, k.fy, k.cx, k.cy}, depth.scale_mm, color ? &rgb : nullptr, ms_since(start));
}

std::vector<Pose> Estimator::estimate(const DepthMetres& depth, const Intrinsics& k, const ColorRgb8* color) {
  const auto start = Clock::now();
  check_view(depth.data, depth.width, depth.height, depth.row_stride_bytes, "depth image");
  // To the model's own unit, rounded; what uint16 cannot hold (or is no measurement) becomes 0.
  const double unit_m = impl_->weights->config().depth_to_m;
  std::vector<uint16_t> units(size_t(depth.width) * depth.height);
  for (int r = 0; r < depth.height; ++r) {
    const float* src = row(depth.data, depth.width, depth.row_stride_bytes, r);
    uint16_t* dst = &units[size_t(r) * depth.width];
    for (int c = 0; c < depth.width; ++c) {
      const double u = std::round(double(src[c]) / unit_m);
      dst[c] = std::isfinite(u) && u > 0 && u <= 65535 ? uint16_t(u) : 0;
    }
  }
  const DepthImage input{depth.width, depth.height, std::move(units)};
  const ColorImage rgb = color ? color_image(*color, depth.width, depth.height) : ColorImage{};
  return impl_->run(input, {k.fx, k.fy, k.cx, k.cy}, unit_m * 1000.0, color ? &rgb : nullptr, ms_since(start));
}

ModelInput Estimator::model_input(const DepthU16& depth, const Intrinsics& k, const ColorRgb8* color) const {
  const DepthImage input{depth.width, depth.height, packed_depth(depth)};
  const ColorImage rgb = color ? color_image(*color, depth.width, depth.height) : ColorImage{};
  FramePlan plan;
  impl_->search->plan(*impl_->estimator, input, {k.fx, k.fy, k.cx, k.cy}, depth.scale_mm, color ? &rgb : nullptr, plan);
  if (plan.windows.empty()) throw Error("no window of the frame holds enough depth for the network");
  NetworkWindow& w = plan.windows[0];
  return {std::move(w.depth.data), w.depth.width, w.depth.height, {w.camera.fx, w.camera.fy, w.camera.cx, w.camera.cy},
          std::move(w.color.rgb)};
}

const ModelSummary& Estimator::model() const { return impl_->summary; }
std::string Estimator::tuning_report() const { return impl_->tuning; }
std::string Estimator::device_name() const { return impl_->context->caps().name; }
std::string Estimator::driver_description() const { return impl_->context->caps().driver_description(); }
const FrameStats& Estimator::last_frame() const { return impl_->last; }

std::string Estimator::timings_report() const {
  std::string out = "per stage (" + device_name() + "):\n" + impl_->last_times.table();
  if (impl_->profile) out += "\nGPU per op:\n" + impl_->estimator->profile().table();
  return out + "\n" + memory_report();
}

std::string Estimator::memory_report() const {
  const MemoryPlanStats& m = impl_->estimator->memory();
  const uint64_t budget = impl_->context->caps().memory_budget_bytes;
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  char text[512];
  std::snprintf(text, sizeof text,
                "device memory (%s storage): weights %.1f MiB (UPerHead 3x3 convolutions %s), activation arena %.1f MiB "
                "(%.1f MiB without reuse), inputs and outputs %.1f MiB, peak %.1f MiB (budget: %s)\n"
                "host: staging peak %.1f MiB, process peak RSS %.1f MiB\n",
                precision_name(impl_->estimator->precision()), m.constant_bytes / 1048576.0,
                impl_->estimator->uses_winograd() ? "Winograd" : "direct",
                m.arena_bytes / 1048576.0, m.intermediate_bytes / 1048576.0, m.io_bytes / 1048576.0,
                m.device_peak_bytes / 1048576.0, budget ? (std::to_string(budget >> 20) + " MiB").c_str() : "none",
                m.staging_peak_bytes / 1048576.0, usage.ru_maxrss / 1024.0);
  return text;
}

MemoryInUse Estimator::memory_in_use() const {
  const Allocator& a = impl_->context->allocator();
  return {a.stats(MemoryKind::Device).reserved_blocks, a.stats(MemoryKind::Staging).reserved_blocks};
}

}  // namespace vkpose
