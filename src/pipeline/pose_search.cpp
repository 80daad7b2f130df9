#include "core/clock.h"
#include "src/pipeline/pose_search.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <cmath>

#include "core/error.h"
#include "src/pipeline/object_points.h"
#include "src/pipeline/pose_hypotheses.h"

namespace vkpose {
namespace {


// ICP in two depths: every hypothesis briefly, the most promising ones to convergence.
constexpr int kCoarseIterations = 5, kFullIterations = 30, kFullyRefined = 3;
constexpr double kPointsRadius = 0.65;  // of the diameter: the measured points taken around the centre
constexpr int kMinObjectPoints = 20;
constexpr double kSameObject = 0.2;  // of the diameter: two network centres this close are one object
// The object's up axis in its model frame (BOP and LineMod models stand on their +z).
const Eigen::Vector3d kObjectUp = Eigen::Vector3d::UnitZ();

IcpOptions icp_options(double diameter, int iterations) {
  IcpOptions o;
  o.max_iterations = iterations;
  o.front_facing_only = true;
  o.min_step_m = 1e-4, o.min_step_rad = 1e-4;  // a tenth of a millimetre: far below what verification tells apart
  o.max_distance_m = 0.3 * diameter;
  o.inlier_m = std::max(0.004, 0.04 * diameter);
  return o;
}

// Which of two verified poses explains the frame better: the larger share of agreeing visible
// pixels, then more agreeing pixels.
bool better(const DepthAgreement& a, const DepthAgreement& b) {
  return a.score != b.score ? a.score > b.score : a.agree > b.agree;
}

PoseStage stage(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, bool found) { return {R, t, found}; }

std::string percent(double v) { return std::to_string(int(std::lround(100 * v))) + " %"; }

}  // namespace

PoseSearch::PoseSearch(const ModelWeights& weights, SearchSettings settings)
    : PoseSearch(weights.config(), weights.objects(), read_surfaces(weights), settings) {}

std::vector<SurfaceModel> PoseSearch::read_surfaces(const ModelWeights& weights) {
  std::vector<SurfaceModel> out;
  for (const ObjectInfo& o : weights.objects()) out.push_back(read_surface(weights, o));
  return out;
}

PoseSearch::PoseSearch(const ModelConfig& config, std::vector<ObjectInfo> objects, std::vector<SurfaceModel> surfaces,
                       SearchSettings settings)
    : config_(config), objects_info_(std::move(objects)), settings_(settings) {
  if (surfaces.size() != objects_info_.size())
    throw Error("PoseSearch: " + std::to_string(surfaces.size()) + " surfaces for " + std::to_string(objects_info_.size()) +
                " objects");
  if (settings_.max_windows < 1 || settings_.max_windows > 64)
    throw Error("max_windows " + std::to_string(settings_.max_windows) + ": expected 1 to 64");
  if (settings_.yaw_hypotheses < 1 || settings_.yaw_hypotheses > 360)
    throw Error("yaw_hypotheses " + std::to_string(settings_.yaw_hypotheses) + ": expected 1 to 360");
  for (SurfaceModel& surface : surfaces) {
    ObjectModel m;
    m.surface = std::move(surface);
    if (!m.surface.empty()) {
      m.index = std::make_unique<SurfaceIndex>(m.surface.points);
      m.spacing_m = surface_point_spacing(m.surface);
    }
    objects_.push_back(std::move(m));
  }
}

bool PoseSearch::has_surfaces() const {
  return std::any_of(objects_.begin(), objects_.end(), [](const ObjectModel& m) { return !m.surface.empty(); });
}

void PoseSearch::prepare_window(const PoseEstimator& network, const DepthImage& frame, const CameraIntrinsics& camera,
                                double depth_scale_mm, const ColorImage* color, const MappingOptions& mapping,
                                NetworkWindow& w) const {
  const ModelConfig& c = config_;
  const CameraMapping m = plan_camera_mapping(frame.width, frame.height, c.img_w, c.img_h, mapping);
  if (m.identity()) {
    w.depth = frame;
    w.camera = camera;
    if (color) w.color = *color;
  } else {
    w.depth.width = c.img_w, w.depth.height = c.img_h;
    map_depth(m, frame.data.data(), w.depth.data);
    w.camera = map_intrinsics(m, camera);
    if (color) {
      w.color.width = c.img_w, w.color.height = c.img_h;
      map_color(m, color->rgb.data(), w.color.rgb);
    }
  }
  w.camera.width = w.camera.height = 0;
  const bool resized = m.resized_width != m.in_width || m.resized_height != m.in_height;
  w.rect = resized ? std::array<int, 4>{0, 0, frame.width, frame.height} : std::array<int, 4>{m.x0, m.y0, c.img_w, c.img_h};
  network.prepare(w.depth, w.camera, depth_scale_mm, nullptr, w.prepared);
}

void PoseSearch::plan(const PoseEstimator& network, const DepthImage& depth, const CameraIntrinsics& camera, double depth_scale_mm, const ColorImage* color,
                      FramePlan& out) const {
  const ModelConfig& c = config_;
  if (!(depth_scale_mm > 0) || !std::isfinite(depth_scale_mm)) throw Error("the depth scale must be a positive number");
  if (int64_t(depth.data.size()) != int64_t(depth.width) * depth.height) throw Error("depth image data has the wrong size");
  validate_intrinsics(camera, "camera");
  check_depth_range(depth, depth_scale_mm, c);  // a frame with (almost) no depth is a sensor fault, not an empty scene
  const InputPlan ip = plan_input(c, depth.width, depth.height, camera, settings_.fit, settings_.crop_x, settings_.crop_y);
  CameraIntrinsics cam = camera;
  const DepthImage* frame = &depth;
  if (ip.rescale) {
    out.rescaled.width = ip.to_focal.out_width, out.rescaled.height = ip.to_focal.out_height;
    map_depth(ip.to_focal, depth.data.data(), out.rescaled.data);
    cam = map_intrinsics(ip.to_focal, camera);
    frame = &out.rescaled;
    if (color) {
      out.rescaled_color.width = out.rescaled.width, out.rescaled_color.height = out.rescaled.height;
      map_color(ip.to_focal, color->rgb.data(), out.rescaled_color.rgb);
      color = &out.rescaled_color;
    }
  }
  out.searched = ip.search;
  to_metric_depth(frame->data, frame->width, frame->height, depth_scale_mm / 1000.0, cam, out.scene);
  out.planes.clear(), out.proposals.clear();
  if (!ip.search) {
    out.windows.resize(1);
    prepare_window(network, *frame, cam, depth_scale_mm, color, ip.mapping, out.windows[0]);
    return;
  }
  size_t windows = 0;  // out.windows[0, windows) hold this frame's; the rest keep their buffers for it
  auto add_window = [&](const MappingOptions& m) {
    if (out.windows.size() == windows) out.windows.emplace_back();
    prepare_window(network, *frame, cam, depth_scale_mm, color, m, out.windows[windows]);
    ++windows;
  };
  ProposalOptions po;
  std::vector<double> diameters;
  for (const ObjectInfo& o : objects_info_) diameters.push_back(o.diameter);
  std::nth_element(diameters.begin(), diameters.begin() + diameters.size() / 2, diameters.end());
  po.diameter_m = diameters[diameters.size() / 2];
  po.max_proposals = settings_.max_windows;
  po.seed = network.seed();
  Proposals p = propose_objects(out.scene, po);
  out.planes = std::move(p.planes);
  out.proposals = std::move(p.objects);
  for (const ObjectProposal& pr : out.proposals) {
    MappingOptions m;
    m.mode = MappingMode::Crop;
    m.crop_x = std::clamp(int(std::lround(pr.pixel.x() - c.img_w / 2.0)), 0, frame->width - c.img_w);
    m.crop_y = std::clamp(int(std::lround(pr.pixel.y() - c.img_h / 2.0)), 0, frame->height - c.img_h);
    try {
      add_window(m);
    } catch (const Error&) {
      // a window with too little depth for the network: the next proposal's
    }
  }
  out.windows.resize(windows);
}

void PoseSearch::run(PoseEstimator& network, const FramePlan& plan, std::vector<HeadOutputs>& heads, double* ms) const {
  const auto start = Clock::now();
  heads.resize(plan.windows.size());
  for (size_t i = 0; i < plan.windows.size(); ++i) {
    FrameInputs in;
    in.color = config_.uses_color() ? &plan.windows[i].color : nullptr;
    heads[i] = network.run_network(plan.windows[i].prepared, in);
  }
  if (ms) *ms = ms_since(start);
}

std::vector<VerifiedPose> PoseSearch::finish(const FramePlan& plan, const std::vector<HeadOutputs>& heads,
                                             WorkerPool& workers, SearchTimes* times) const {
  if (heads.size() != plan.windows.size())
    throw Error("finish: " + std::to_string(heads.size()) + " network outputs for " + std::to_string(plan.windows.size()) +
                " windows");
  const auto start = Clock::now();
  const std::vector<ObjectInfo>& objects = objects_info_;
  // network[w][i]: the network's pose of object i on window w (not found where it has none).
  std::vector<std::vector<ObjectPose>> poses(heads.size(), std::vector<ObjectPose>(objects.size()));
  PoseOptions voting = recovery_options(config_);
  voting.workers = &workers;
  for (size_t w = 0; w < heads.size(); ++w) {
    for (size_t i = 0; i < objects.size(); ++i) {
      ObjectPose& p = poses[w][i];
      p.class_index = objects[i].class_index, p.object_id = objects[i].id, p.name = objects[i].name;
      p.reason = "the network labels no point with the class";
    }
    for (ObjectPose& p : recover_poses(heads[w], objects_info_, voting))
      for (size_t i = 0; i < objects.size(); ++i)
        if (objects[i].class_index == p.class_index) poses[w][i] = std::move(p);
  }
  const double voting_ms = ms_since(start);
  const bool multi_object = config_.dataset == "ycb";
  std::vector<VerifiedPose> out;
  for (size_t i = 0; i < objects.size(); ++i) {
    std::vector<ObjectPose> per_window;
    bool any = false;
    for (auto& wp : poses) per_window.push_back(wp[i]), any = any || wp[i].found;
    if (multi_object && !any) continue;  // a multi-object model reports the objects it detects
    out.push_back(verify_object(plan, per_window, i, workers));
  }
  if (times) times->voting = voting_ms, times->refine_verify = ms_since(start) - voting_ms;
  return out;
}

// Why a verified pose is not taken, or "" when it passes every test of SearchSettings.
std::string PoseSearch::verification_failure(const DepthAgreement& a) const {
  const SearchSettings& s = settings_;
  if (a.in_image_fraction < s.min_in_image)
    return "verification: at its best pose only " + percent(a.in_image_fraction) + " of the object would be inside the image (at least " +
           percent(s.min_in_image) + " needed)";
  if (a.visible_fraction < s.min_visible)
    return "verification: at its best pose only " + percent(a.visible_fraction) + " of the object would be visible (at least " +
           percent(s.min_visible) + " needed)";
  if (a.score < s.min_score)
    return "verification: " + percent(a.score) + " of the object's visible pixels agree with the measured depth (at least " +
           percent(s.min_score) + " needed)";
  if (a.outline_fraction < s.min_outline)
    return "verification: the measured depth steps back at only " + percent(a.outline_fraction) +
           " of the object's outline (at least " + percent(s.min_outline) + " needed: elsewhere the surface goes on beyond it)";
  return "";
}

VerifiedPose PoseSearch::verify_object(const FramePlan& plan, const std::vector<ObjectPose>& network, size_t i,
                                       WorkerPool& workers) const {
  const ObjectInfo& object = objects_info_[i];
  const ObjectModel& model = objects_[i];
  VerifiedPose vp;
  if (network.empty()) {
    vp.pose.class_index = object.class_index, vp.pose.object_id = object.id, vp.pose.name = object.name;
    vp.pose.reason = plan.searched ? "no object-like cluster of depth points in the frame (object proposals)"
                                   : "the frame has no window the network could run on";
    vp.refinement = "none: no network pose";
    return vp;
  }
  vp.pose = network[0];
  vp.network = stage(network[0].R, network[0].t, network[0].found);
  vp.refined = vp.network;
  const auto first_found = std::find_if(network.begin(), network.end(), [](const ObjectPose& p) { return p.found; });
  if (first_found == network.end()) {
    vp.refinement = "none: no network pose";
    return vp;
  }
  vp.window = int(first_found - network.begin());
  vp.window_rect = plan.windows[size_t(vp.window)].rect;
  vp.pose = *first_found;
  vp.initial = stage(vp.pose.R, vp.pose.t, true);
  if (!settings_.refine || model.surface.empty()) {
    vp.refinement = !settings_.refine ? "none: refinement off" : "none: the model has no surface for '" + object.name + "'";
    return vp;
  }
  vp.refinement = "icp";
  const Eigen::Vector3d centre_obj(object.center[0], object.center[1], object.center[2]);
  const double d = object.diameter;
  AgreementOptions ao;
  ao.tolerance_m = settings_.agreement_tolerance * d;
  ao.surface_spacing_m = model.spacing_m;
  ObjectPointsOptions po;
  po.radius_m = kPointsRadius * d;
  po.plane_margin_m = std::max(0.004, 0.6 * ao.tolerance_m);

  struct Candidate {
    IcpResult icp;
    PoseHypothesis start;
    DepthAgreement agreement;
    int window = 0;
  };
  auto refined = [&](const std::vector<Eigen::Vector3f>& points, const PoseHypothesis& start, int iterations, int window) {
    Candidate c{refine_pose(model.surface, *model.index, points, start.R, start.t, icp_options(d, iterations)), start, {}, window};
    c.agreement = depth_agreement(model.surface, c.icp.R, c.icp.t, plan.scene, ao);
    return c;
  };
  // One window: its best verified candidate (and, for the first, the network's pose refined alone).
  struct WindowResult {
    std::optional<Candidate> best;
    std::optional<PoseStage> refined_network;
    int hypotheses = 0;
  };
  // A window whose network pose puts the object where an earlier window did adds nothing.
  std::vector<bool> repeats(network.size(), false);
  for (size_t w = 0; w < network.size(); ++w)
    for (size_t e = 0; e < w && network[w].found; ++e)
      if (network[e].found && !repeats[e] &&
          ((network[w].R * centre_obj + network[w].t) - (network[e].R * centre_obj + network[e].t)).norm() < kSameObject * d)
        repeats[w] = true;
  auto search_window = [&](size_t w) {
    WindowResult out;
    const ObjectPose& p = network[w];
    if (!p.found || repeats[w]) return out;
    const Eigen::Vector3d centre = p.R * centre_obj + p.t;
    const std::vector<Eigen::Vector3f> points = object_points(plan.scene, plan.planes, centre, po);
    if (int(points.size()) < kMinObjectPoints) return out;
    // Turns about the supporting plane's normal (the object's up axis when it stands there; without a
    // plane, its model +z as the network sees it), of the network's pose and of it set upright.
    const Eigen::Vector3d axis = plan.planes.empty() ? Eigen::Vector3d(p.R.col(2)) : plan.planes[0].normal;
    std::vector<PoseHypothesis> hyps = yaw_hypotheses(p.R, p.t, centre, axis, settings_.yaw_hypotheses);
    if (!plan.planes.empty() && settings_.yaw_hypotheses > 1)
      for (const PoseHypothesis& h : upright_yaw_hypotheses(p.R, p.t, centre, kObjectUp, axis, settings_.yaw_hypotheses))
        hyps.push_back(h);
    if (w == 0) {
      const IcpResult r = refined(points, hyps[0], kFullIterations, 0).icp;
      out.refined_network = stage(r.R, r.t, true);
    }
    std::vector<Eigen::Vector3f> sparse;  // every other point: enough to rank the hypotheses
    for (size_t k = 0; k < points.size(); k += 2) sparse.push_back(points[k]);
    std::vector<Candidate> coarse;
    for (const PoseHypothesis& h : hyps) coarse.push_back(refined(sparse, h, kCoarseIterations, int(w)));
    out.hypotheses = int(hyps.size());
    std::sort(coarse.begin(), coarse.end(), [](const Candidate& a, const Candidate& b) { return better(a.agreement, b.agreement); });
    for (size_t k = 0; k < coarse.size() && k < size_t(kFullyRefined); ++k) {
      Candidate c = refined(points, {coarse[k].icp.R, coarse[k].icp.t}, kFullIterations, int(w));
      c.start = coarse[k].start;
      if (!out.best || better(c.agreement, out.best->agreement)) out.best = c;
    }
    return out;
  };
  // The windows are independent: side by side on the workers, their results in window order.
  std::vector<WindowResult> results(network.size());
  workers.parallel_for(network.size(), [&](size_t w) { results[w] = search_window(w); });
  std::optional<Candidate> best;
  for (const WindowResult& r : results) {
    vp.hypotheses += r.hypotheses;
    if (r.best && (!best || better(r.best->agreement, best->agreement))) best = r.best;
  }
  if (results[0].refined_network) vp.refined = *results[0].refined_network;
  if (!best) {
    vp.pose.found = false;
    vp.pose.reason = "too few measured points around the network's pose to refine and verify it";
    vp.pose.R.setIdentity(), vp.pose.t.setZero(), vp.pose.score = 0;
    return vp;
  }
  vp.window = best->window;
  vp.window_rect = plan.windows[size_t(best->window)].rect;
  vp.pose.n_points = network[size_t(best->window)].n_points;
  vp.pose.n_inliers = network[size_t(best->window)].n_inliers;
  vp.initial = stage(best->start.R, best->start.t, true);
  vp.residual_m = best->icp.residual_m, vp.inlier_fraction = best->icp.inlier_fraction;
  vp.agreement = best->agreement;
  vp.verified = true;
  vp.pose.score = best->agreement.score;
  vp.pose.reason = verification_failure(best->agreement);
  vp.pose.found = vp.pose.reason.empty();
  if (vp.pose.found) {
    vp.pose.R = best->icp.R, vp.pose.t = best->icp.t;
  } else {
    vp.pose.R.setIdentity(), vp.pose.t.setZero();
  }
  return vp;
}

}  // namespace vkpose
