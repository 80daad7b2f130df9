// vkpose estimate: one depth frame to poses (JSON on stdout), optional overlay and timings.
// vkpose dump:     the same frame with every intermediate written for weights_converter/verify.py;
//                  --choose and --indices replay the reference's point selection and point-level
//                  indices (the dump's pre.cld_*_idx stay the engine's own KNN results).
// vkpose bench:    frames per second and per-stage times over K frames.
#include <cstdio>
#include <sstream>

#include "engine/error.h"
#include "src/cli/commands.h"
#include "src/cli/frame_setup.h"
#include "src/io/bop_dataset.h"
#include "src/io/overlay.h"
#include "src/io/ply_mesh.h"
#include "src/json.h"
#include "src/preprocess/point_selection.h"

namespace vkpose {
namespace {

std::string poses_json(const Frame& f, const FrameResult& r) {
  std::ostringstream s;
  s.precision(9);
  s << "{\n  \"model\": " << json_quote(f.weights->path()) << ",\n  \"valid_pixels\": " << r.valid_pixels
    << ",\n  \"objects\": [";
  for (size_t i = 0; i < r.poses.size(); ++i) {
    const ObjectPose& p = r.poses[i];
    // Not-found poses are the identity and found poses finite (recover_poses), so the JSON is valid.
    s << (i ? "," : "") << "\n    {\"id\": " << p.object_id << ", \"name\": " << json_quote(p.name) << ", \"found\": "
      << (p.found ? "true" : "false");
    if (!p.found) s << ", \"reason\": " << json_quote(p.reason);
    s << ",\n     \"R\": [";
    for (int a = 0; a < 3; ++a)
      s << (a ? ", " : "") << "[" << p.R(a, 0) << ", " << p.R(a, 1) << ", " << p.R(a, 2) << "]";
    s << "],\n     \"t\": [" << p.t(0) << ", " << p.t(1) << ", " << p.t(2) << "], \"n_points\": " << p.n_points
      << ", \"score\": " << p.score << "}";
  }
  s << "\n  ]\n}\n";
  return s.str();
}

// The first image's instances of a BOP scene_gt.json (mm), as poses for the overlay (m).
std::vector<ObjectPose> ground_truth(const std::string& path) {
  const auto gt = read_scene_gt(path);
  if (gt.empty()) throw Error(path + ": no image in the ground truth");
  std::vector<ObjectPose> out;
  for (const BopGt& g : gt.begin()->second) {
    ObjectPose p;
    p.object_id = g.obj_id, p.R = g.R, p.t = g.t / 1000.0, p.found = true;
    out.push_back(p);
  }
  return out;
}

}  // namespace

int cmd_estimate(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--seed", "--overlay", "--mesh", "--gt"},
            {"--timings"});
  o.require_distinct("--overlay", {"--model", "--depth", "--camera", "--color", "--mesh", "--gt"});
  Frame f = load_frame(o);
  std::vector<std::vector<Eigen::Vector3d>> mesh_points;
  if (o.has("--mesh")) {  // PLY in mm, drawn in the overlay
    std::vector<Eigen::Vector3d> pts;
    for (const Eigen::Vector3d& v : read_ply(o.get("--mesh")).vertices) pts.push_back(v / 1000.0);
    mesh_points.push_back(std::move(pts));
  }
  Context ctx;
  EstimatorOptions eo;
  eo.seed = uint32_t(o.integer("--seed", 0, 0, UINT32_MAX));
  eo.profile = o.flag("--timings");
  PoseEstimator est(ctx, f.weights, f.depth.height, f.depth.width, eo);
  FrameInputs in;
  in.color = f.color ? &*f.color : nullptr;
  FrameResult r = est.estimate(f.depth, f.camera, f.depth_scale_mm, in);
  const double first_frame_ms = r.times.total;
  if (eo.profile) r = est.estimate(f.depth, f.camera, f.depth_scale_mm, in);  // steady state, shaders compiled
  if (o.has("--overlay"))
    write_overlay(o.get("--overlay"), f.depth, f.camera, f.weights->objects(), r.poses, mesh_points,
                  o.has("--gt") ? ground_truth(o.get("--gt")) : std::vector<ObjectPose>{});
  std::fputs(poses_json(f, r).c_str(), stdout);
  if (eo.profile) {
    std::fprintf(stderr, "\nper stage, second frame (%s; the first, with shader compilation, took %.0f ms):\n%s",
                 ctx.caps().name.c_str(), first_frame_ms, r.times.table().c_str());
    std::fprintf(stderr, "\nGPU per op:\n%s", est.profile().table().c_str());
  }
  return 0;
}

int cmd_dump(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--seed", "--choose", "--indices", "--out"});
  o.require_distinct("--out", {"--model", "--depth", "--camera", "--color", "--choose", "--indices"});
  Frame f = load_frame(o);
  Context ctx;
  EstimatorOptions eo;
  eo.seed = uint32_t(o.integer("--seed", 0, 0, UINT32_MAX));
  eo.keep_intermediates = true;
  eo.replay_indices = o.has("--indices");
  PoseEstimator est(ctx, f.weights, f.depth.height, f.depth.width, eo);
  std::vector<int32_t> choose;
  PointIndices indices;
  FrameInputs in;
  in.color = f.color ? &*f.color : nullptr;
  if (o.has("--choose")) {
    choose = read_choose_file(o.get("--choose"), f.weights->config().n_points, int64_t(f.depth.width) * f.depth.height);
    in.choose = &choose;
  }
  if (o.has("--indices")) {
    indices = read_point_indices(o.get("--indices"), f.weights->config());
    in.indices = &indices;
  }
  est.estimate(f.depth, f.camera, f.depth_scale_mm, in);
  write_tensor_file(o.required("--out"), est.intermediates(), {{"vkpose.dump", "1"}});
  return 0;
}

int cmd_bench(const std::vector<std::string>& args) {
  Options o(args, {"--model", "--depth", "--camera", "--depth-scale", "--color", "--frames"});
  Frame f = load_frame(o);
  FrameInputs in;
  in.color = f.color ? &*f.color : nullptr;
  const int frames = int(o.integer("--frames", 5, 1, 1000000));
  Context ctx;
  EstimatorOptions eo;
  eo.profile = true;
  PoseEstimator est(ctx, f.weights, f.depth.height, f.depth.width, eo);
  est.estimate(f.depth, f.camera, f.depth_scale_mm, in);  // warm-up: pipeline compilation
  StageTimes sum;
  for (int i = 0; i < frames; ++i) {
    StageTimes t = est.estimate(f.depth, f.camera, f.depth_scale_mm, in).times;
    for (auto [a, b] : {std::pair{&sum.fill_and_select, t.fill_and_select}, {&sum.upload_run_readback, t.upload_run_readback},
                        {&sum.preprocess, t.preprocess}, {&sum.image_branch, t.image_branch},
                        {&sum.point_branch, t.point_branch}, {&sum.heads, t.heads}, {&sum.voting, t.voting},
                        {&sum.fit, t.fit}, {&sum.total, t.total}})
      *a += b / frames;
  }
  std::printf("%s, %dx%d, %d points, %d frames: %.3f frames/s (%.1f ms per frame)\n\nmean per stage:\n%s",
              ctx.caps().name.c_str(), f.depth.width, f.depth.height, f.weights->config().n_points, frames,
              1000.0 / sum.total, sum.total, sum.table().c_str());
  std::printf("\nGPU per op (last frame):\n%s", est.profile().table().c_str());
  std::printf("\nactivation arena %.1f MiB (%.1f MiB without reuse), weights %.1f MiB, device peak %.1f MiB\n",
              est.memory().arena_bytes / 1048576.0, est.memory().intermediate_bytes / 1048576.0,
              est.memory().constant_bytes / 1048576.0, est.memory().device_peak_bytes / 1048576.0);
  return 0;
}

}  // namespace vkpose
