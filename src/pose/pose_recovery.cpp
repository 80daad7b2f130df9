#include "src/pose/pose_recovery.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/clock.h"
#include "core/error.h"
#include "src/pose/kabsch.h"
#include "src/pose/mean_shift.h"

namespace vkpose {
namespace {

void expect_size(const std::vector<float>& v, size_t n, const char* name, const HeadOutputs& h) {
  if (v.size() != n)
    throw Error(std::string("head outputs: ") + name + " has " + std::to_string(v.size()) + " values, expected " +
                std::to_string(n) + " (N = " + std::to_string(h.n_points) + ", classes " +
                std::to_string(h.n_classes) + ", keypoints " + std::to_string(h.n_kps) + ")");
  for (float x : v)
    if (!std::isfinite(x)) throw Error(std::string("head outputs: ") + name + " holds a NaN or an infinity");
}

Eigen::Vector3f row3(const std::vector<float>& v, size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

// Centre votes of all points (point − centre offset), float32 like the reference.
std::vector<Eigen::Vector3f> centre_votes(const HeadOutputs& h) {
  std::vector<Eigen::Vector3f> v(h.n_points);
  for (int n = 0; n < h.n_points; ++n) v[n] = row3(h.points, n) - row3(h.ctr_ofs, n);
  return v;
}

// Keypoint and centre voting, then best_fit_transform, for one class given its member points (official cal_frame_poses).
ObjectPose vote_object(const HeadOutputs& h, const std::vector<Eigen::Vector3f>& ctr_votes,
                       const std::vector<int>& members, const ObjectInfo& obj, const PoseOptions& o) {
  ObjectPose p;
  p.class_index = obj.class_index;
  p.object_id = obj.id;
  p.name = obj.name;
  p.n_points = int(members.size());
  p.keypoints.assign(h.n_kps + 1, Eigen::Vector3f::Zero());
  if (members.empty()) {
    p.reason = "no point was labelled with this class";
    return p;
  }
  const MeanShiftOptions ms{o.bandwidth, o.max_iter};
  std::vector<Eigen::Vector3f> votes(members.size());
  for (size_t i = 0; i < members.size(); ++i) votes[i] = ctr_votes[members[i]];
  MeanShiftResult centre = mean_shift(votes, ms);
  if (centre.inlier_count == 0) centre.inliers[0] = 1, centre.inlier_count = 1;  // as the reference; unreachable
  p.keypoints[h.n_kps] = centre.mode;
  p.n_inliers = centre.inlier_count;
  auto vote_keypoint = [&](size_t k) {
    std::vector<Eigen::Vector3f> kp_votes;
    kp_votes.reserve(size_t(centre.inlier_count));
    for (size_t i = 0; i < members.size(); ++i) {
      if (!centre.inliers[i]) continue;
      const size_t n = members[i];
      const size_t at = n * size_t(h.n_kps) * 3 + k * 3;
      kp_votes.emplace_back(h.points[3 * n] - h.kp_ofs[at], h.points[3 * n + 1] - h.kp_ofs[at + 1],
                            h.points[3 * n + 2] - h.kp_ofs[at + 2]);
    }
    p.keypoints[k] = mean_shift(kp_votes, ms).mode;
  };
  if (o.workers) {
    o.workers->parallel_for(size_t(h.n_kps), vote_keypoint);
  } else {
    for (size_t k = 0; k < size_t(h.n_kps); ++k) vote_keypoint(k);
  }
  const auto fit_start = Clock::now();
  std::vector<Eigen::Vector3d> model, voted;
  for (int k = 0; k < h.n_kps; ++k) model.emplace_back(obj.keypoints[k][0], obj.keypoints[k][1], obj.keypoints[k][2]);
  model.emplace_back(obj.center[0], obj.center[1], obj.center[2]);
  for (const auto& v : p.keypoints) voted.push_back(v.cast<double>());
  const RigidTransform T = fit_rigid_transform(model, voted);
  if (o.timings)
    o.timings->fit_ms += ms_since(fit_start);
  bool finite = T.R.allFinite() && T.t.allFinite();
  for (const auto& v : p.keypoints) finite = finite && v.allFinite();
  if (!finite) {
    p.reason = "the voted keypoints or the fitted pose are not finite";
    return p;
  }
  p.R = T.R;
  p.t = T.t;
  p.found = true;
  p.score = double(p.n_inliers) / double(p.n_points);
  return p;
}

std::vector<int> members_of(const std::vector<int>& labels, int cls) {
  std::vector<int> m;
  for (size_t n = 0; n < labels.size(); ++n)
    if (labels[n] == cls) m.push_back(int(n));
  return m;
}

const ObjectInfo* find_object(const std::vector<ObjectInfo>& objects, int cls) {
  for (const ObjectInfo& o : objects)
    if (o.class_index == cls) return &o;
  return nullptr;
}

void check_object(const ObjectInfo& o, const HeadOutputs& h) {
  if (int(o.keypoints.size()) != h.n_kps)
    throw Error("object '" + o.name + "' has " + std::to_string(o.keypoints.size()) + " keypoints, the heads predict " +
                std::to_string(h.n_kps));
  if (o.class_index <= 0 || o.class_index >= h.n_classes)
    throw Error("object '" + o.name + "' has class index " + std::to_string(o.class_index) + " outside 1.." +
                std::to_string(h.n_classes - 1));
}

}  // namespace

void HeadOutputs::validate() const {
  if (n_points <= 0 || n_classes < 2 || n_kps <= 0)
    throw Error("head outputs: need N > 0, ≥ 2 classes and ≥ 1 keypoint (N = " + std::to_string(n_points) +
                ", classes " + std::to_string(n_classes) + ", keypoints " + std::to_string(n_kps) + ")");
  const size_t n = size_t(n_points);
  expect_size(points, n * 3, "points [N,3]", *this);
  expect_size(seg_logits, n * n_classes, "seg_logits [N,n_classes]", *this);
  expect_size(ctr_ofs, n * 3, "ctr_ofs [N,3]", *this);
  expect_size(kp_ofs, n * n_kps * 3, "kp_ofs [N,n_kps*3]", *this);
}

HeadOutputs HeadOutputs::from_torch_layout(std::vector<float> points, const std::vector<float>& seg_cn,
                                           std::vector<float> ctr_n3, const std::vector<float>& kp_kn3, int n_points,
                                           int n_classes, int n_kps) {
  HeadOutputs h;
  h.n_points = n_points, h.n_classes = n_classes, h.n_kps = n_kps;
  h.points = std::move(points);
  h.ctr_ofs = std::move(ctr_n3);
  const size_t N = size_t(n_points);
  if (seg_cn.size() != N * n_classes || kp_kn3.size() != N * n_kps * 3)
    throw Error("head outputs (torch layout): seg or kp offsets do not match N = " + std::to_string(n_points));
  h.seg_logits.resize(seg_cn.size());
  for (size_t c = 0; c < size_t(n_classes); ++c)
    for (size_t n = 0; n < N; ++n) h.seg_logits[n * n_classes + c] = seg_cn[c * N + n];
  h.kp_ofs.resize(kp_kn3.size());
  for (size_t k = 0; k < size_t(n_kps); ++k)
    for (size_t n = 0; n < N; ++n)
      for (size_t d = 0; d < 3; ++d) h.kp_ofs[(n * n_kps + k) * 3 + d] = kp_kn3[(k * N + n) * 3 + d];
  h.validate();
  return h;
}

std::vector<int> segment_labels(const HeadOutputs& h) {
  std::vector<int> labels(h.n_points);
  for (int n = 0; n < h.n_points; ++n) {
    const float* row = &h.seg_logits[size_t(n) * h.n_classes];
    int best = 0;
    for (int c = 1; c < h.n_classes; ++c)
      if (row[c] > row[best]) best = c;
    labels[n] = best;
  }
  return labels;
}

std::vector<int> refine_labels_by_centre_clusters(const HeadOutputs& h, const std::vector<int>& labels,
                                                  const std::vector<ObjectInfo>& objects, const PoseOptions& o) {
  std::set<int> id_set;
  for (int l : labels)
    if (l > 0) id_set.insert(l);
  if (id_set.empty()) return labels;
  const std::vector<int> ids(id_set.begin(), id_set.end());
  const std::vector<Eigen::Vector3f> votes = centre_votes(h);
  std::vector<Eigen::Vector3f> centres;
  for (int id : ids) {
    std::vector<Eigen::Vector3f> v;
    for (int n : members_of(labels, id)) v.push_back(votes[n]);
    centres.push_back(mean_shift(v, {o.bandwidth, o.max_iter}).mode);
  }
  std::vector<float> limit;
  for (int id : ids) {
    const ObjectInfo* obj = find_object(objects, id);
    if (!obj || !(obj->radius > 0)) return labels;  // the official code's KeyError fallback
    limit.push_back(float(obj->radius * 0.8));
  }
  std::vector<int> refined = labels;
  for (int n = 0; n < h.n_points; ++n) {
    if (labels[n] <= 0) continue;
    int best = 0;
    float best_d = (votes[n] - centres[0]).norm();
    for (size_t j = 1; j < centres.size(); ++j) {
      const float d = (votes[n] - centres[j]).norm();
      if (d < best_d) best_d = d, best = int(j);
    }
    if (best_d < limit[best]) refined[n] = ids[best];
  }
  return refined;
}

namespace {
std::vector<ObjectPose> recover_poses_untimed(const HeadOutputs& h, const std::vector<ObjectInfo>& objects,
                                              const PoseOptions& o) {
  h.validate();
  for (const ObjectInfo& obj : objects) check_object(obj, h);
  const std::vector<int> labels = segment_labels(h);
  const std::vector<Eigen::Vector3f> votes = centre_votes(h);
  std::vector<ObjectPose> poses;
  if (!o.multi_object) {
    for (const ObjectInfo& obj : objects) poses.push_back(vote_object(h, votes, members_of(labels, obj.class_index), obj, o));
    return poses;
  }
  const std::vector<int> refined = o.centre_cluster_filter ? refine_labels_by_centre_clusters(h, labels, objects, o) : labels;
  const std::set<int> ids(labels.begin(), labels.end());  // classes of the raw mask (official)
  for (int id : ids) {
    const ObjectInfo* obj = id > 0 ? find_object(objects, id) : nullptr;
    if (obj) poses.push_back(vote_object(h, votes, members_of(refined, id), *obj, o));
  }
  return poses;
}

}  // namespace

std::vector<ObjectPose> recover_poses(const HeadOutputs& h, const std::vector<ObjectInfo>& objects,
                                      const PoseOptions& o) {
  const auto start = Clock::now();
  const double fit_before = o.timings ? o.timings->fit_ms : 0;
  std::vector<ObjectPose> poses = recover_poses_untimed(h, objects, o);
  if (o.timings) {
    const double total = ms_since(start);
    o.timings->voting_ms += total - (o.timings->fit_ms - fit_before);
  }
  return poses;
}

PoseOptions recovery_options(const ModelConfig& c) {
  PoseOptions po;
  po.bandwidth = float(c.meanshift_bw);
  po.max_iter = c.meanshift_max_iter;
  po.multi_object = c.dataset == "ycb";
  return po;
}

}  // namespace vkpose
