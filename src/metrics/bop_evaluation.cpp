#include "src/metrics/bop_evaluation.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>

#include "core/error.h"
#include "src/io/ply_mesh.h"
#include "core/json.h"
#include "src/metrics/numpy_sum.h"

namespace vkpose {
namespace {

std::string id6(int id) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", id);
  return b;
}

bool normalised_by_diameter(BopErrorType t) { return t != BopErrorType::MSPD; }

}  // namespace

const char* bop_error_name(BopErrorType t) {
  switch (t) {
    case BopErrorType::MSSD: return "mssd";
    case BopErrorType::MSPD: return "mspd";
    case BopErrorType::ADD: return "add";
    case BopErrorType::ADI: return "adi";
    case BopErrorType::AD: return "ad";
  }
  return "?";
}

BopErrorType parse_bop_error(const std::string& name) {
  for (BopErrorType t : {BopErrorType::MSSD, BopErrorType::MSPD, BopErrorType::ADD, BopErrorType::ADI, BopErrorType::AD})
    if (name == bop_error_name(t)) return t;
  throw InputError("unknown BOP error type '" + name + "' (mssd, mspd, add, adi, ad)");
}

std::vector<double> bop_thresholds(BopErrorType t) {
  std::vector<double> th;
  // np.arange(0.05, 0.51, 0.05) and np.arange(5, 51, 5): start + i·step.
  if (t == BopErrorType::MSSD)
    for (int i = 0; i < 10; ++i) th.push_back(0.05 + i * 0.05);
  else if (t == BopErrorType::MSPD)
    for (int i = 0; i < 10; ++i) th.push_back(5.0 + i * 5.0);
  else
    th.push_back(0.1);
  return th;
}

BopDataset load_bop_dataset(const std::string& dir, const BopDatasetOptions& o) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw InputError(dir + ": BOP dataset folder not found");
  BopDataset d;
  d.targets = read_targets((fs::path(dir) / o.targets).string());
  const fs::path models = fs::path(dir) / o.models;
  d.models_info = read_models_info((models / "models_info.json").string());
  for (const auto& [obj_id, info] : d.models_info) {
    const fs::path ply = models / ("obj_" + id6(obj_id) + ".ply");
    d.models[obj_id] = read_ply(ply.string()).vertices;
    d.symmetries[obj_id] = symmetry_transformations(info, o.max_sym_disc_step);
  }
  const fs::path cam = fs::path(dir) / "camera.json";
  if (fs::exists(cam)) {
    const Json j = Json::parse_file(cam.string());
    if (j.has("width")) d.image_width = int(j.at("width").integer(cam.string() + " width"));
  }
  std::set<int> scene_ids;
  for (const BopTarget& t : d.targets) scene_ids.insert(t.scene_id);
  for (int s : scene_ids) {
    const fs::path sd = fs::path(dir) / o.split / id6(s);
    BopScene& scene = d.scenes[s];
    scene.gt = read_scene_gt((sd / "scene_gt.json").string());
    scene.camera = read_scene_camera((sd / "scene_camera.json").string());
    scene.visib_fract = read_scene_gt_visib_fract((sd / "scene_gt_info.json").string());
  }
  for (const BopTarget& t : d.targets) {
    const BopScene& sc = d.scenes.at(t.scene_id);
    if (!sc.gt.count(t.im_id) || !sc.camera.count(t.im_id) || !sc.visib_fract.count(t.im_id))
      throw InputError(dir + ": target scene " + std::to_string(t.scene_id) + " image " + std::to_string(t.im_id) +
                  " is missing from scene_gt, scene_gt_info or scene_camera");
    if (sc.visib_fract.at(t.im_id).size() != sc.gt.at(t.im_id).size())
      throw InputError(dir + ": scene_gt_info and scene_gt disagree on image " + std::to_string(t.im_id));
    if (!d.models.count(t.obj_id)) throw InputError(dir + ": no model for target object " + std::to_string(t.obj_id));
  }
  return d;
}

std::vector<BopEstimateErrors> calc_bop_errors(const BopDataset& data, const std::vector<BopEstimate>& estimates,
                                               BopErrorType type) {
  // (scene, im, obj) -> estimates in file order
  std::map<std::tuple<int, int, int>, std::vector<const BopEstimate*>> by_target;
  for (const BopEstimate& e : estimates) by_target[{e.scene_id, e.im_id, e.obj_id}].push_back(&e);
  // Targets in bop_toolkit's order: scene, then image, then object in file order of first appearance.
  std::map<int, std::map<int, std::vector<BopTarget>>> org;
  for (const BopTarget& t : data.targets) {
    auto& v = org[t.scene_id][t.im_id];
    auto it = std::find_if(v.begin(), v.end(), [&](const BopTarget& x) { return x.obj_id == t.obj_id; });
    if (it == v.end()) v.push_back(t);
    else *it = t;
  }
  std::vector<BopEstimateErrors> out;
  for (const auto& [scene_id, images] : org) {
    const BopScene& scene = data.scenes.at(scene_id);
    for (const auto& [im_id, targets] : images) {
      const std::vector<BopGt>& gts = scene.gt.at(im_id);
      const Eigen::Matrix3d& K = scene.camera.at(im_id).K;
      for (const BopTarget& t : targets) {
        auto it = by_target.find({scene_id, im_id, t.obj_id});
        if (it == by_target.end()) continue;
        std::vector<int> order(it->second.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int b) { return it->second[a]->score > it->second[b]->score; });
        order.resize(std::min<size_t>(order.size(), size_t(t.inst_count)));
        const auto& pts = data.models.at(t.obj_id);
        const BopModelInfo& info = data.models_info.at(t.obj_id);
        const auto& syms = data.symmetries.at(t.obj_id);
        for (int est_id : order) {
          const BopEstimate& e = *it->second[est_id];
          BopEstimateErrors r{scene_id, im_id, t.obj_id, est_id, e.score, {}};
          const RigidPose pe{e.R, e.t};
          for (size_t gt_id = 0; gt_id < gts.size(); ++gt_id) {
            if (gts[gt_id].obj_id != t.obj_id) continue;
            const RigidPose pg{gts[gt_id].R, gts[gt_id].t};
            const bool spheres_overlap = (e.t - pg.t).norm() < info.diameter;
            double err = std::numeric_limits<double>::infinity();
            const bool symmetric = !info.symmetries_discrete.empty() || !info.symmetries_continuous.empty();
            switch (type) {
              case BopErrorType::MSPD: err = mspd_error(pe, pg, K, pts, syms); break;
              case BopErrorType::MSSD: if (spheres_overlap) err = mssd_error(pe, pg, pts, syms); break;
              case BopErrorType::ADD: if (spheres_overlap) err = add_error(pe, pg, pts); break;
              case BopErrorType::ADI: if (spheres_overlap) err = adi_error(pe, pg, pts); break;
              case BopErrorType::AD:
                if (spheres_overlap) err = symmetric ? adi_error(pe, pg, pts) : add_error(pe, pg, pts);
                break;
            }
            r.errors[int(gt_id)] = err;
          }
          out.push_back(std::move(r));
        }
      }
    }
  }
  return out;
}

BopRecall calc_bop_recall(const BopDataset& data, const std::vector<BopEstimateErrors>& errors, BopErrorType type,
                          double threshold) {
  BopRecall r;
  r.threshold = threshold;
  std::map<int, int> obj_targets, obj_tps;
  for (const auto& [obj_id, info] : data.models_info) obj_targets[obj_id] = 0, obj_tps[obj_id] = 0;
  // Target images, and the inst_count of each target object in them.
  std::map<std::pair<int, int>, std::map<int, int>> images;
  for (const BopTarget& t : data.targets) images[{t.scene_id, t.im_id}][t.obj_id] = t.inst_count;
  std::map<std::tuple<int, int, int>, std::vector<const BopEstimateErrors*>> by_obj;
  for (const BopEstimateErrors& e : errors) by_obj[{e.scene_id, e.im_id, e.obj_id}].push_back(&e);

  for (const auto& [key, inst_count] : images) {
    const BopScene& scene = data.scenes.at(key.first);
    const std::vector<BopGt>& gts = scene.gt.at(key.second);
    const std::vector<double>& visib = scene.visib_fract.at(key.second);
    r.gt_count += int(gts.size());
    // visib_gt_min = -1: the inst_count most visible GTs of each target object are valid.
    std::vector<int> by_visib(gts.size());
    for (size_t i = 0; i < gts.size(); ++i) by_visib[i] = int(i);
    std::stable_sort(by_visib.begin(), by_visib.end(), [&](int a, int b) { return visib[a] > visib[b]; });
    std::vector<bool> valid(gts.size(), false);
    std::map<int, int> to_add = inst_count;
    for (int g : by_visib) {
      auto it = to_add.find(gts[g].obj_id);
      if (it != to_add.end() && it->second > 0) valid[g] = true, --it->second;
    }
    for (size_t g = 0; g < gts.size(); ++g)
      if (valid[g]) ++r.targets_count, ++obj_targets[gts[g].obj_id];
    std::set<int> im_objs;
    for (const BopGt& g : gts) im_objs.insert(g.obj_id);
    for (int obj_id : im_objs) {
      auto it = by_obj.find({key.first, key.second, obj_id});
      if (it == by_obj.end()) continue;
      const double norm = normalised_by_diameter(type) ? 1.0 / data.models_info.at(obj_id).diameter
                                                       : 640.0 / data.image_width;
      std::vector<const BopEstimateErrors*> ests = it->second;
      std::stable_sort(ests.begin(), ests.end(), [](auto* a, auto* b) { return a->score > b->score; });
      std::set<int> matched;
      for (const BopEstimateErrors* e : ests) {
        int best_gt = -1;
        double best = threshold;
        for (const auto& [gt_id, err] : e->errors) {
          const double en = normalised_by_diameter(type) ? err / data.models_info.at(obj_id).diameter : norm * err;
          if (valid[gt_id] && !matched.count(gt_id) && en < best) best_gt = gt_id, best = en;
        }
        if (best_gt >= 0) {
          matched.insert(best_gt);
          ++r.tp_count;
          ++obj_tps[obj_id];
        }
      }
    }
  }
  r.recall = r.targets_count ? double(r.tp_count) / r.targets_count : 0.0;
  for (const auto& [obj_id, n] : obj_targets) r.obj_recalls[obj_id] = n ? double(obj_tps[obj_id]) / n : 0.0;
  return r;
}

BopScore score_bop(const BopDataset& data, const std::vector<BopEstimate>& estimates, BopErrorType type) {
  return score_bop_errors(data, calc_bop_errors(data, estimates, type), type);
}

BopScore score_bop_errors(const BopDataset& data, const std::vector<BopEstimateErrors>& errors, BopErrorType type) {
  BopScore s;
  s.type = type;
  std::vector<double> recalls;
  for (double th : bop_thresholds(type)) {
    s.per_threshold.push_back(calc_bop_recall(data, errors, type, th));
    recalls.push_back(s.per_threshold.back().recall);
  }
  s.average_recall = numpy_mean(recalls);
  return s;
}

}  // namespace vkpose
