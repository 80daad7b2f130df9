// vkpose::bop::evaluate: the Estimator over a BOP dataset's target images.
#include <chrono>
#include <cstdio>
#include <optional>
#include <set>

#include <vkpose/io.h>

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

  std::vector<BopEstimate> estimates;
  for (size_t i = 0; i < images.size(); ++i) {
    const auto [scene, im] = images[i];
    const std::string path = image_path(data, scene, "depth", im);
    const io::DepthFile depth = io::read_depth_png(path);
    std::optional<io::ColorFile> color;  // BOP keeps the colour images beside depth/, in rgb/
    if (est.model().color_input) color = io::read_color_png(image_path(data, scene, "rgb", im));
    const BopCamera& bc = d.scenes.at(scene).camera.at(im);
    const Intrinsics camera{bc.K(0, 0), bc.K(1, 1), bc.K(0, 2), bc.K(1, 2)};
    const auto start = std::chrono::steady_clock::now();
    std::vector<Pose> poses;
    try {
      const ColorRgb8 rgb = color ? color->view() : ColorRgb8{};
      poses = est.estimate(depth.view(bc.depth_scale), camera, color ? &rgb : nullptr);
    } catch (const std::exception& e) {
      throw Error(path + ": " + e.what());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (const Pose& p : poses) {
      if (!p.found) continue;
      BopEstimate b;
      b.scene_id = scene, b.im_id = im, b.obj_id = p.id, b.score = p.score, b.time = seconds;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) b.R(r, c) = p.R[r][c];
        b.t(r) = p.t[r] * 1000.0;
      }
      estimates.push_back(b);
    }
    if (progress) progress(i + 1, images.size());
  }
  write_bop_results(results_csv, estimates);
  return {images.size(), estimates.size(), accuracy_of(score_pvn3d(d, estimates))};
}

}  // namespace vkpose::bop
