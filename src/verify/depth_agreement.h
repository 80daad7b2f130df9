// Verification of a pose hypothesis: the object's surface points rendered at the pose as small
// tangent discs (surfels) into a z-buffer over the object's projected box, compared pixel by pixel
// with the measured depth.
#pragma once
#include <Eigen/Core>

#include "src/scene/metric_depth.h"
#include "src/scene/surface_model.h"

namespace vkpose {

struct AgreementOptions {
  double tolerance_m = 0.01;
  // The surface points' spacing, sqrt(area / count): the discs' radius. 0 = estimate it on every
  // call (about a millisecond); set it once per model from surface_point_spacing().
  double surface_spacing_m = 0;
};

struct DepthAgreement {
  int rendered = 0;    // pixels the object covers at the pose (front surface, within the image)
  int agree = 0;       // measured depth within tolerance of the rendered depth
  int free_space = 0;  // measured depth farther than rendered + tolerance: the sensor sees through where the object would be
  int occluded = 0;    // measured depth nearer than rendered - tolerance: something in front
  int unmeasured = 0;  // no measurement (0)
  double score = 0;    // agree / (agree + free_space), 0 when that is 0: the share of the object's visible pixels whose depth agrees
  double visible_fraction = 0;  // (agree + free_space) / rendered
  double in_image_fraction = 0;  // share of the front-facing surface points that project into the image
  // Just outside the rendered outline (2 pixels out from each outline pixel): the measured depth
  // jumps back beyond the tolerance (an edge) or continues at the object's depth; measurements in
  // front (occluders) and missing ones do not count.
  int outline_edges = 0, outline_continued = 0;
  double outline_fraction = 1;  // outline_edges / (outline_edges + outline_continued), 1 when neither
};

// For points sampled uniformly at random by area the mean nearest-neighbour distance is
// 0.5 sqrt(area / count), so this returns twice the mean over the model's points (0 for fewer than 2).
double surface_point_spacing(const SurfaceModel& model);

// Throws an Error when depth.z does not hold width x height values or the model's normals do not
// match its points.
DepthAgreement depth_agreement(const SurfaceModel& model, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                               const MetricDepth& depth, const AgreementOptions& o);

}  // namespace vkpose
