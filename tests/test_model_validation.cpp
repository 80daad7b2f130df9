// validate_model_config / validate_model_objects (models/format/model_validation.h): every field out of
// its documented range is refused with a message naming the source, the field and the value.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "models/format/model_validation.h"
#include "models/format/model_weights.h"
#include "tests/test_data.h"

namespace vkpose {
namespace {

const std::string kTinyModel = test_data_dir() + "/tiny/model.vkpw";

std::string config_error(const std::function<void(ModelConfig&)>& edit) {
  ModelConfig c = ModelWeights::load(kTinyModel).config();
  edit(c);
  try {
    validate_model_config(c, "m.vkpw vkpose.config");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string objects_error(const std::function<void(std::vector<ObjectInfo>&)>& edit) {
  const ModelWeights w = ModelWeights::load(kTinyModel);
  std::vector<ObjectInfo> objects = w.objects();
  edit(objects);
  try {
    validate_model_objects(objects, w.config(), "m.vkpw vkpose.objects");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ModelValidation, TheTinyModelIsValid) {
  EXPECT_EQ(config_error([](ModelConfig&) {}), "");
  EXPECT_EQ(objects_error([](std::vector<ObjectInfo>&) {}), "");
}

TEST(ModelValidation, EveryConfigFieldIsRangeChecked) {
  const double nan = std::nan(""), inf = INFINITY;
  const std::vector<std::pair<std::string, std::function<void(ModelConfig&)>>> cases = {
      {"'name' = \"\"", [](ModelConfig& c) { c.name = ""; }},
      {"'dataset' = \"kitti\", allowed: \"linemod\" or \"ycb\"", [](ModelConfig& c) { c.dataset = "kitti"; }},
      {"'img_h' = 0, allowed: an integer in [16, 4096]", [](ModelConfig& c) { c.img_h = 0; }},
      {"'img_w' = 100000", [](ModelConfig& c) { c.img_w = 100000; }},
      {"'in_chans' = 4", [](ModelConfig& c) { c.in_chans = 4; }},
      {"'patch_size' = 0", [](ModelConfig& c) { c.patch_size = 0; }},
      {"'embed_dim' = -8", [](ModelConfig& c) { c.embed_dim = -8; }},
      {"'window_size' = 0", [](ModelConfig& c) { c.window_size = 0; }},
      {"'mlp_ratio' = 1000", [](ModelConfig& c) { c.mlp_ratio = 1000; }},
      {"'depths[0]' = 100000000, allowed: an integer in [1, 64]", [](ModelConfig& c) { c.depths[0] = 100000000; }},
      {"'depths' = a list of 0", [](ModelConfig& c) { c.depths.clear(); }},
      {"'num_heads' = a list of 3", [](ModelConfig& c) { c.num_heads.pop_back(); }},
      {"'num_heads[1]' = 3, allowed: a divisor of the stage width 16", [](ModelConfig& c) { c.num_heads[1] = 3; }},
      {"'ln_eps' = nan", [nan](ModelConfig& c) { c.ln_eps = float(nan); }},
      {"'shift_mask_value' = inf", [inf](ModelConfig& c) { c.shift_mask_value = float(inf); }},
      {"'uper_channels' = 0", [](ModelConfig& c) { c.uper_channels = 0; }},
      {"'uper_pool_scales[0]' = 0", [](ModelConfig& c) { c.uper_pool_scales[0] = 0; }},
      {"'randla_in_c' = 6", [](ModelConfig& c) { c.randla_in_c = 6; }},
      {"'randla_fc0_out' = 0", [](ModelConfig& c) { c.randla_fc0_out = 0; }},
      {"'randla_k' = 0", [](ModelConfig& c) { c.randla_k = 0; }},
      {"'randla_d_out[0]' = 7, allowed: an even integer", [](ModelConfig& c) { c.randla_d_out[0] = 7; }},
      {"'randla_sub_ratio[2]' = 0", [](ModelConfig& c) { c.randla_sub_ratio[2] = 0; }},
      {"'randla_bn_eps' = -1", [](ModelConfig& c) { c.randla_bn_eps = -1; }},
      {"'randla_leaky_slope' = 2", [](ModelConfig& c) { c.randla_leaky_slope = 2; }},
      {"'head_hidden' = 0", [](ModelConfig& c) { c.head_hidden = 0; }},
      {"'n_points' = 0", [](ModelConfig& c) { c.n_points = 0; }},
      {"'n_points' = 100, allowed: at least the product of 'randla_sub_ratio'", [](ModelConfig& c) { c.n_points = 100; }},
      {"'n_kps' = 0", [](ModelConfig& c) { c.n_kps = 0; }},
      {"'n_classes' = 1", [](ModelConfig& c) { c.n_classes = 1; }},
      {"'depth_to_m' = 0", [](ModelConfig& c) { c.depth_to_m = 0; }},
      {"'fill_max_depth' = nan, allowed: a finite number in (0, 100] (metres)", [nan](ModelConfig& c) { c.fill_max_depth = nan; }},
      {"'fill_max_depth' = 1e+300", [](ModelConfig& c) { c.fill_max_depth = 1e300; }},
      {"'meanshift_bw' = 0, allowed: a finite number in [0.0001, 1] (metres)", [](ModelConfig& c) { c.meanshift_bw = 0; }},
      {"'meanshift_bw' = -0.04", [](ModelConfig& c) { c.meanshift_bw = -0.04; }},
      {"'meanshift_bw' = inf", [inf](ModelConfig& c) { c.meanshift_bw = inf; }},
      {"'meanshift_bw' = nan", [nan](ModelConfig& c) { c.meanshift_bw = nan; }},
      {"'meanshift_bw' = 1e+30", [](ModelConfig& c) { c.meanshift_bw = 1e30; }},
      {"'meanshift_max_iter' = 0", [](ModelConfig& c) { c.meanshift_max_iter = 0; }},
      {"'normal_kernel' = 0", [](ModelConfig& c) { c.normal_kernel = 0; }},
      {"'normal_dist_thr' = 0", [](ModelConfig& c) { c.normal_dist_thr = 0; }},
      {"'normal_diff_thr' = -1", [](ModelConfig& c) { c.normal_diff_thr = -1; }},
      {"'min_valid_points' = 0", [](ModelConfig& c) { c.min_valid_points = 0; }},
  };
  for (const auto& [want, edit] : cases) {
    const std::string e = config_error(edit);
    EXPECT_NE(e.find("m.vkpw vkpose.config: " + want), std::string::npos) << "want: " << want << "\n got: " << e;
  }
}

TEST(ModelValidation, EveryObjectFieldIsRangeChecked) {
  const double nan = std::nan("");
  const std::vector<std::pair<std::string, std::function<void(std::vector<ObjectInfo>&)>>> cases = {
      {"'objects' = []", [](auto& o) { o.clear(); }},
      {"'objects[0].name' = \"\"", [](auto& o) { o[0].name = ""; }},
      {"'objects[0].name' = a string with control characters", [](auto& o) { o[0].name = "a\nb"; }},
      {"'objects[0] ('driller').id' = 0", [](auto& o) { o[0].id = 0; }},
      {"'objects[0] ('driller').class_index' = 2, allowed: an integer in [1, 1]", [](auto& o) { o[0].class_index = 2; }},
      {"'objects[0] ('driller').keypoints' = 7 keypoints, allowed: 8 keypoints", [](auto& o) { o[0].keypoints.pop_back(); }},
      {"'objects[0] ('driller').keypoints[3][1]' = nan", [nan](auto& o) { o[0].keypoints[3][1] = nan; }},
      {"'objects[0] ('driller').center[2]' = 1e+20", [](auto& o) { o[0].center[2] = 1e20; }},
      {"'objects[0] ('driller').diameter' = 0, allowed: a finite number in (0, 10] (metres)", [](auto& o) { o[0].diameter = 0; }},
      {"'objects[0] ('driller').radius' = nan", [nan](auto& o) { o[0].radius = nan; }},
      {"'objects[1] ('driller').class_index' = 1, allowed: one object per class", [](auto& o) { o.push_back(o[0]); }},
  };
  for (const auto& [want, edit] : cases) {
    const std::string e = objects_error(edit);
    EXPECT_NE(e.find("m.vkpw vkpose.objects: " + want), std::string::npos) << "want: " << want << "\n got: " << e;
  }
}

}  // namespace
}  // namespace vkpose
