#include "src/verify/depth_agreement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "src/refine/surface_index.h"

namespace vkpose {
namespace {

// Nearer points are ignored: no depth sensor measures there, and their discs would cover much of the frame.
constexpr double kNearPlane_m = 0.05;

struct Surfel {
  Eigen::Vector3d centre, normal;  // camera frame
  double normal_dot_centre;        // < 0: facing the camera
  int u0, u1, v0, v1;              // the pixels its disc can cover (inclusive, within the image)
};

}  // namespace

double surface_point_spacing(const SurfaceModel& model) {
  if (model.points.size() < 2) return 0;
  const SurfaceIndex index(model.points);
  double sum = 0;
  for (size_t i = 0; i < model.points.size(); ++i) sum += std::sqrt(index.nearest_other(int(i)).squared_distance);
  return 2.0 * sum / double(model.points.size());
}

DepthAgreement depth_agreement(const SurfaceModel& model, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                               const MetricDepth& depth, const AgreementOptions& o) {
  const int W = depth.width, H = depth.height;
  if (W < 0 || H < 0 || depth.z.size() != size_t(W) * size_t(H))
    throw Error("depth_agreement: the depth frame holds " + std::to_string(depth.z.size()) + " values, not " +
                std::to_string(W) + " x " + std::to_string(H));
  if (model.normals.size() != model.points.size())
    throw Error("depth_agreement: the surface model has " + std::to_string(model.points.size()) + " points but " +
                std::to_string(model.normals.size()) + " normals");
  DepthAgreement out;
  if (W == 0 || H == 0 || model.empty()) return out;
  const double radius = o.surface_spacing_m > 0 ? o.surface_spacing_m : surface_point_spacing(model);
  const CameraIntrinsics& cam = depth.camera;
  const double f = std::max(cam.fx, cam.fy);

  // Front-facing points in front of the camera, each with the pixel square that bounds its disc.
  std::vector<Surfel> surfels;
  surfels.reserve(model.points.size());
  int front_facing = 0;
  int box_u0 = W, box_u1 = -1, box_v0 = H, box_v1 = -1;
  for (size_t i = 0; i < model.points.size(); ++i) {
    const Eigen::Vector3d c = R * model.points[i].cast<double>() + t;
    if (!(c.z() >= kNearPlane_m && c.z() > 2 * radius)) continue;  // also drops NaN poses
    const Eigen::Vector3d n = R * model.normals[i].cast<double>();
    const double nc = n.dot(c);
    if (!(nc < 0)) continue;  // back-facing (its rays would meet the disc from behind, see below)
    ++front_facing;
    const Eigen::Vector2d uv = depth.project(c);
    // The disc lies in the sphere of `radius` about c; its image, stretched by off-axis perspective
    // (|c| / z), fits in this half-width.
    const double half = f * radius * c.norm() / (c.z() * (c.z() - radius));
    if (!(uv.x() + half >= 0 && uv.x() - half <= W - 1 && uv.y() + half >= 0 && uv.y() - half <= H - 1)) continue;
    Surfel s{c, n, nc, int(std::max(0.0, std::ceil(uv.x() - half))), int(std::min(W - 1.0, std::floor(uv.x() + half))),
             int(std::max(0.0, std::ceil(uv.y() - half))), int(std::min(H - 1.0, std::floor(uv.y() + half)))};
    if (s.u0 > s.u1 || s.v0 > s.v1) continue;
    box_u0 = std::min(box_u0, s.u0), box_u1 = std::max(box_u1, s.u1);
    box_v0 = std::min(box_v0, s.v0), box_v1 = std::max(box_v1, s.v1);
    surfels.push_back(s);
  }
  out.in_image_fraction = front_facing > 0 ? double(surfels.size()) / front_facing : 0.0;
  if (surfels.empty()) return out;

  // The nearest disc per pixel: each pixel's ray meets the disc's plane at depth (n·c) / (n·ray)
  // (the ray has z = 1), inside the disc when that point is within `radius` of the centre.
  const int bw = box_u1 - box_u0 + 1, bh = box_v1 - box_v0 + 1;
  constexpr float kEmpty = std::numeric_limits<float>::infinity();
  std::vector<float> zbuf(size_t(bw) * size_t(bh), kEmpty);
  const double r2 = radius * radius;
  for (const Surfel& s : surfels)
    for (int v = s.v0; v <= s.v1; ++v) {
      const double ry = (v - cam.cy) / cam.fy;
      float* row = zbuf.data() + size_t(v - box_v0) * size_t(bw);
      for (int u = s.u0; u <= s.u1; ++u) {
        const double rx = (u - cam.cx) / cam.fx;
        const double den = s.normal.x() * rx + s.normal.y() * ry + s.normal.z();
        if (!(den < 0)) continue;  // the ray meets the disc edge-on or from behind
        const double z = s.normal_dot_centre / den;
        const double dx = rx * z - s.centre.x(), dy = ry * z - s.centre.y(), dz = z - s.centre.z();
        if (dx * dx + dy * dy + dz * dz > r2) continue;
        row[u - box_u0] = std::min(row[u - box_u0], float(z));
      }
    }

  const float tol = float(o.tolerance_m);
  for (int v = box_v0; v <= box_v1; ++v)
    for (int u = box_u0; u <= box_u1; ++u) {
      const float rendered = zbuf[size_t(v - box_v0) * size_t(bw) + size_t(u - box_u0)];
      if (rendered == kEmpty) continue;
      ++out.rendered;
      const float measured = depth.at(u, v);
      if (!(measured > 0)) ++out.unmeasured;
      else if (measured > rendered + tol) ++out.free_space;
      else if (measured < rendered - tol) ++out.occluded;
      else ++out.agree;
    }
  // The silhouette's edges: beside each rendered pixel whose 4-neighbour is not rendered, the
  // measured depth kEdgeStep pixels further out either jumps back (an object's outline against
  // what is behind it) or continues at the object's depth (the pose sits on a larger surface).
  constexpr int kEdgeStep = 2;
  auto rendered_at = [&](int u, int v) {
    if (u < box_u0 || u > box_u1 || v < box_v0 || v > box_v1) return kEmpty;
    return zbuf[size_t(v - box_v0) * size_t(bw) + size_t(u - box_u0)];
  };
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int v = box_v0; v <= box_v1; ++v)
    for (int u = box_u0; u <= box_u1; ++u) {
      const float rendered = rendered_at(u, v);
      if (rendered == kEmpty) continue;
      for (int k = 0; k < 4; ++k) {
        if (rendered_at(u + du[k], v + dv[k]) != kEmpty) continue;
        const int uo = u + kEdgeStep * du[k], vo = v + kEdgeStep * dv[k];
        if (uo < 0 || uo >= W || vo < 0 || vo >= H || rendered_at(uo, vo) != kEmpty) continue;
        const float measured = depth.at(uo, vo);
        if (!(measured > 0)) continue;
        if (measured > rendered + tol) ++out.outline_edges;
        else if (measured >= rendered - tol) ++out.outline_continued;
      }
    }
  const int outline = out.outline_edges + out.outline_continued;
  out.outline_fraction = outline > 0 ? double(out.outline_edges) / outline : 1.0;
  const int visible = out.agree + out.free_space;
  out.score = visible > 0 ? double(out.agree) / visible : 0.0;
  out.visible_fraction = out.rendered > 0 ? double(visible) / out.rendered : 0.0;
  return out;
}

}  // namespace vkpose
