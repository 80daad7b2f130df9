// vkpose::bop::evaluate: the Estimator over a BOP dataset's target images (and its frames
// without the object), scored for each step of the estimator.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include <vkpose/io.h>

#include "core/clock.h"
#include "core/error.h"
#include "core/json.h"
#include "engine/error.h"
#include "src/api/bop_internal.h"
#include "src/io/bop_results.h"

namespace vkpose::bop {
namespace {

std::string image_path(const Dataset& d, int scene, const char* folder, int im) {
  char tail[64];
  std::snprintf(tail, sizeof tail, "/%06d/%s/%06d.png", scene, folder, im);
  return d.dir + "/" + d.split + tail;
}

struct Negatives {
  int scene_id = 0, obj_id = 0;
  std::vector<int> im_ids;
};

Negatives read_negatives(const Dataset& d) {
  const std::string path = d.negatives.front() == '/' ? d.negatives : d.dir + "/" + d.negatives;
  const Json j = Json::parse_file(path);
  Negatives n;
  n.scene_id = int(j.at("scene_id", path).integer(path + " scene_id"));
  n.obj_id = int(j.at("obj_id", path).integer(path + " obj_id"));
  for (const Json& v : j.at("im_ids", path).array(path + " im_ids")) n.im_ids.push_back(int(v.integer(path + " im_ids")));
  return n;
}

BopEstimate estimate_of(int scene, int im, int obj_id, double score, double seconds, const std::array<std::array<double, 3>, 3>& R,
                        const std::array<double, 3>& t) {
  BopEstimate b;
  b.scene_id = scene, b.im_id = im, b.obj_id = obj_id, b.score = score, b.time = seconds;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) b.R(r, c) = R[r][c];
    b.t(r) = t[r] * 1000.0;
  }
  return b;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Accuracy and the median rotation / translation errors against each target's first instance.
StageAccuracy stage_accuracy(const std::string& name, const BopDataset& d, const std::vector<BopEstimate>& estimates) {
  StageAccuracy s;
  s.stage = name;
  s.accuracy = accuracy_of(score_pvn3d(d, estimates));
  std::vector<double> rot, trans;
  for (const BopTarget& t : d.targets) {
    const BopGt* gt = nullptr;
    for (const BopGt& g : d.scenes.at(t.scene_id).gt.at(t.im_id))
      if (g.obj_id == t.obj_id && !gt) gt = &g;
    const BopEstimate* best = nullptr;
    for (const BopEstimate& e : estimates)
      if (e.scene_id == t.scene_id && e.im_id == t.im_id && e.obj_id == t.obj_id && (!best || e.score > best->score)) best = &e;
    if (!gt || !best) {
      rot.push_back(std::numeric_limits<double>::infinity());
      trans.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    const double c = std::clamp(((best->R.transpose() * gt->R).trace() - 1) / 2, -1.0, 1.0);
    rot.push_back(std::acos(c) * 180 / M_PI);
    trans.push_back((best->t - gt->t).norm());
  }
  s.median_rotation_deg = median(rot), s.median_translation_mm = median(trans);
  return s;
}

}  // namespace

Run evaluate(Estimator& est, const Dataset& data, const std::string& results_csv,
             const std::function<void(size_t, size_t)>& progress) {
  BopDataset d = load_bop_dataset(data.dir, options_of(data));
  std::set<int> ids;
  for (const auto& [id, name] : est.model().objects) ids.insert(id);
  std::vector<BopTarget> targets;  // only the model's objects can be estimated
  for (const BopTarget& t : d.targets)
    if (ids.count(t.obj_id)) targets.push_back(t);
  if (targets.empty()) throw Error(data.dir + ": no target of the model's objects in " + data.targets);
  d.targets = targets;
  std::set<std::pair<int, int>> seen;  // (scene, image), in target order
  std::vector<std::pair<int, int>> images;
  for (const BopTarget& t : targets)
    if (seen.insert({t.scene_id, t.im_id}).second) images.push_back({t.scene_id, t.im_id});
  std::optional<Negatives> negatives;
  if (!data.negatives.empty()) negatives = read_negatives(data);
  const size_t n_negatives = negatives ? negatives->im_ids.size() : 0;

  // One frame: its found poses, or (no depth there) an error naming the image.
  auto run_frame = [&](int scene, int im, double* ms) {
    const std::string path = image_path(data, scene, "depth", im);
    const io::DepthFile depth = io::read_depth_png(path);
    std::optional<io::ColorFile> color;  // BOP keeps the colour images beside depth/, in rgb/
    if (est.model().color_input) color = io::read_color_png(image_path(data, scene, "rgb", im));
    const BopCamera& bc = d.scenes.at(scene).camera.at(im);
    const Intrinsics camera{bc.K(0, 0), bc.K(1, 1), bc.K(0, 2), bc.K(1, 2)};
    const auto start = Clock::now();
    try {
      const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
      std::vector<Pose> poses = est.estimate(depth.view(bc.depth_scale), camera, color ? &rgb : nullptr);
      *ms = ms_since(start);
      return poses;
    } catch (const DeviceError& e) {  // a lost device stays a DeviceLost
      rethrow_prefixed(e, path + ": ");
    } catch (const std::exception& e) {
      throw Error(path + ": " + e.what());
    }
  };

  Run run;
  std::vector<BopEstimate> network, refined, verified;
  double total_ms = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    const auto [scene, im] = images[i];
    double ms = 0;
    const std::vector<Pose> poses = run_frame(scene, im, &ms);
    total_ms += ms, run.max_ms = std::max(run.max_ms, ms);
    for (const Pose& p : poses) {
      if (p.network.found) network.push_back(estimate_of(scene, im, p.id, 1.0, ms / 1000, p.network.R, p.network.t));
      if (p.refined.found) refined.push_back(estimate_of(scene, im, p.id, 1.0, ms / 1000, p.refined.R, p.refined.t));
      if (p.found) verified.push_back(estimate_of(scene, im, p.id, p.score, ms / 1000, p.R, p.t));
    }
    if (progress) progress(i + 1, images.size() + n_negatives);
  }
  if (negatives) {
    if (!d.scenes.count(negatives->scene_id))
      throw Error(data.negatives + ": scene " + std::to_string(negatives->scene_id) + " has no targets in " + data.targets);
    for (size_t i = 0; i < negatives->im_ids.size(); ++i) {
      double ms = 0;
      const std::vector<Pose> poses = run_frame(negatives->scene_id, negatives->im_ids[i], &ms);
      total_ms += ms, run.max_ms = std::max(run.max_ms, ms);
      ++run.negative_images;
      run.false_positives += std::any_of(poses.begin(), poses.end(), [&](const Pose& p) { return p.found && p.id == negatives->obj_id; });
      if (progress) progress(images.size() + i + 1, images.size() + n_negatives);
    }
  }
  write_bop_results(results_csv, verified);
  run.images = images.size();
  run.estimates = verified.size();
  run.mean_ms = total_ms / double(images.size() + run.negative_images);
  run.stages = {stage_accuracy("network", d, network), stage_accuracy("refined", d, refined),
                stage_accuracy("verified", d, verified)};
  run.accuracy = run.stages.back().accuracy;
  return run;
}

}  // namespace vkpose::bop
