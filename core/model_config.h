// What a model file describes besides its tensors: the network's configuration and the objects
// it recognises. Shared by the model builder (models/), the pipeline (src/) and the API; read
// and validated by models/format/model_weights.h.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace vkpose {

// The camera of the frames a model was trained on (config key "input_camera", pixels). A window
// model saw img_w x img_h windows cut anywhere out of frame_width x frame_height frames of this
// camera; a whole-frame model saw whole frames (frame size = input size).
struct InputCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int frame_width = 0, frame_height = 0;
  bool window = false;
};

struct ModelConfig {
  std::string name, dataset;
  int img_h = 480, img_w = 640;
  // Absent in files converted before the key existed: a whole-frame model whose focal length
  // is not checked.
  std::optional<InputCamera> input_camera;
  // Swin-T
  int in_chans = 3, patch_size = 4, embed_dim = 96, window_size = 7;
  std::vector<int> depths, num_heads;
  int mlp_ratio = 4;
  float ln_eps = 1e-5f, shift_mask_value = -100.f;
  // UPerHead
  int uper_channels = 256;
  std::vector<int> uper_pool_scales;
  // RandLA-Net
  int randla_in_c = 9, randla_fc0_out = 8, randla_k = 16;
  std::vector<int> randla_d_out, randla_sub_ratio;
  float randla_bn_eps = 1e-6f, randla_leaky_slope = 0.2f;
  // heads
  int head_hidden = 128, n_points = 19200, n_kps = 8, n_classes = 2;
  // pre/post-processing
  double depth_to_m = 0.001, fill_max_depth = 3.0, meanshift_bw = 0.04;
  int normal_kernel = 5, normal_dist_thr = 2000, normal_diff_thr = 20, min_valid_points = 400, meanshift_max_iter = 300;
  // What the image branch and point channels 3..5 see: "normal_angles" (the depth-only angle
  // image, LineMod) or "rgb" (the colour image, as the released YCB-Video loader feeds it).
  std::string image_modality = "normal_angles";

  int stages() const { return int(depths.size()); }
  int stage_dim(int i) const { return embed_dim << i; }
  bool uses_color() const { return image_modality == "rgb"; }
  int point_feature_dim() const { return 2 * randla_d_out.at(0); }  // RandLA output channels
  int fused_dim() const { return uper_channels + point_feature_dim(); }
};

struct ObjectInfo {
  std::string name;
  int id = 0, class_index = 0;
  std::vector<std::array<double, 3>> keypoints;  // n_kps, metres, object frame
  std::array<double, 3> center{};
  double diameter = 0;
  double radius = 0;  // metres; YCB centre-cluster mask filter (0 where the file has none)
  bool symmetric = false;
};

}  // namespace vkpose
