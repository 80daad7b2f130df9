// A small z-buffer depth renderer for synthetic test scenes: triangles of posed meshes (model
// units, BOP: mm) seen by a pinhole camera (OpenCV convention; pixel centres at integer (u, v)),
// an optional floor plane, and sensor-like noise and holes. Depth is the camera z, rounded to
// the nearest unit, 0 = nothing.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "src/io/ply_mesh.h"

namespace vkpose {

struct PosedMesh {
  const Mesh* mesh = nullptr;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // model -> camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct Plane {  // points X with normal · X = offset (camera frame)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
};

struct SensorNoise {
  double sigma = 0;          // Gaussian depth noise (units), 0 = none
  double dropout = 0;        // fraction of valid pixels set to 0 at random
  int holes = 0;             // rectangular holes
  int max_hole_size = 24;    // pixels
  double max_depth = 0;      // beyond this the sensor returns 0 (0 = no limit)
  uint32_t seed = 0;
};

// Float z-buffer (0 = empty) of the meshes and the plane, perspective-correct.
std::vector<float> render_depth_float(const CameraIntrinsics& cam, const std::vector<PosedMesh>& meshes,
                                      const Plane* floor = nullptr);
// Rounded to uint16 with the noise and holes applied.
DepthImage render_depth(const CameraIntrinsics& cam, const std::vector<PosedMesh>& meshes, const Plane* floor = nullptr,
                        const SensorNoise& noise = {});

}  // namespace vkpose
