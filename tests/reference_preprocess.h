// Plain C++ references for the preprocessing kernels (weights_converter/reference/preprocess.py; official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item), the exact float64 KNN
// of the Python reference, and a runner that executes add_preprocessing for the tests.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "engine/device.h"
#include "core/model_config.h"
#include "src/preprocess/back_projection.h"

namespace vkpose::test {

// normalSpeed before the median: [H,W,3] raw normals.
std::vector<float> ref_plane_fit_normals(const std::vector<float>& depth, int h, int w, float fx, float fy, int r,
                                         int dist_thr, int diff_thr, float raw_per_mm);
// The per-channel 3x3 median with replicate border, [H,W,3].
std::vector<float> ref_median3(const std::vector<float>& img, int h, int w);
// pseudo_nrm_angle with the C library's acosf, [H,W,3] degrees.
std::vector<float> ref_normal_angles(const std::vector<float>& normals);
// scale_pseudo + uint8 cast, with the hi == lo guard of angle_image.comp, codes as floats.
std::vector<float> ref_angle_image(const std::vector<float>& angles);
// [N,9] point channels: float32 back-projection with correctly rounded divisions.
// The 9 point channels: the given xyz, then image codes and normals at the chosen pixels.
std::vector<float> ref_gather_points(const std::vector<float>& xyz, const std::vector<float>& image,
                                     const std::vector<float>& normals, const std::vector<int32_t>& choose);
// k-NN with the kernel's float32 distance and (distance, index) order.
std::vector<int32_t> ref_knn_f32(const std::vector<float>& support, int sc, const std::vector<float>& query, int qc, int k);

// Checks a k-NN result against exact float64 distances of [rows, 3] points: every row must be
// sorted by distance and hold the k nearest up to ties (a returned point may differ from the
// exact set only when its distance equals the exact k-th distance within `rel_tol`). Returns
// the number of rows whose index set differs from `want` (ties), fails the test otherwise.
int64_t expect_knn_equivalent(const std::vector<int32_t>& got, const std::vector<int32_t>& want,
                              const std::vector<float>& support, const std::vector<float>& query, int k,
                              double rel_tol, const std::string& what);

struct PreprocessResult {
  std::vector<float> normals, angles_deg, angle_image, angle_scale, cld;
  std::vector<std::vector<float>> xyz;
  std::vector<std::vector<int32_t>> nei, sub, interp;
};
// Builds add_preprocessing for `config`, runs it once on these inputs and reads every output.
PreprocessResult run_preprocess_graph(Context& ctx, const ModelConfig& config, const std::vector<float>& filled,
                                      const PinholeCamera& camera, const std::vector<int32_t>& choose);

}  // namespace vkpose::test
