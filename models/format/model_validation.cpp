#include "models/format/model_validation.h"

#include <cmath>
#include <cstdint>
#include <set>

#include "core/error.h"
#include "core/numbers.h"

namespace vkpose {
namespace {

[[noreturn]] void refuse(const std::string& source, const std::string& field, const std::string& value,
                         const std::string& allowed) {
  throw InputError(source + ": '" + field + "' = " + value + ", allowed: " + allowed);
}

void int_in(const std::string& source, const std::string& field, int64_t v, int64_t lo, int64_t hi) {
  if (v < lo || v > hi) refuse(source, field, std::to_string(v), "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

// lo < v <= hi (open_lo) or lo <= v <= hi, and finite.
void real_in(const std::string& source, const std::string& field, double v, double lo, double hi, bool open_lo,
             const char* unit = "") {
  const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi;
  if (!ok)
    refuse(source, field, format_number(v), std::string("a finite number in ") + (open_lo ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + "]" + unit);
}

void list_in(const std::string& source, const std::string& field, const std::vector<int>& v, size_t min_len,
             size_t max_len, int64_t lo, int64_t hi) {
  if (v.size() < min_len || v.size() > max_len)
    refuse(source, field, "a list of " + std::to_string(v.size()),
           "a list of " + std::to_string(min_len) + " to " + std::to_string(max_len) + " integers");
  for (size_t i = 0; i < v.size(); ++i) int_in(source, field + "[" + std::to_string(i) + "]", v[i], lo, hi);
}

void point_in(const std::string& source, const std::string& field, const std::array<double, 3>& p) {
  for (int a = 0; a < 3; ++a) real_in(source, field + "[" + std::to_string(a) + "]", p[a], -10, 10, false, " (metres)");
}

}  // namespace

void validate_model_config(const ModelConfig& c, const std::string& source) {
  if (c.name.empty()) refuse(source, "name", "\"\"", "a non-empty string");
  if (c.dataset != "linemod" && c.dataset != "ycb") refuse(source, "dataset", "\"" + c.dataset + "\"", "\"linemod\" or \"ycb\"");
  if (c.image_modality != "normal_angles" && c.image_modality != "rgb")
    refuse(source, "image_modality", "\"" + c.image_modality + "\"", "\"normal_angles\" or \"rgb\"");
  // Network sizes: the official networks use the defaults of weights_converter/reference/config.py;
  // the bounds keep every tensor and every graph buffer far below what a file can hold.
  int_in(source, "img_h", c.img_h, 16, 4096);
  int_in(source, "img_w", c.img_w, 16, 4096);
  int_in(source, "in_chans", c.in_chans, 3, 3);  // the normal-angle or the RGB image
  int_in(source, "patch_size", c.patch_size, 1, 16);
  int_in(source, "embed_dim", c.embed_dim, 1, 1024);
  int_in(source, "window_size", c.window_size, 1, 32);
  int_in(source, "mlp_ratio", c.mlp_ratio, 1, 16);
  list_in(source, "depths", c.depths, 1, 6, 1, 64);
  list_in(source, "num_heads", c.num_heads, c.depths.size(), c.depths.size(), 1, 256);
  for (int s = 0; s < c.stages(); ++s)
    if (c.stage_dim(s) % c.num_heads[s])
      refuse(source, "num_heads[" + std::to_string(s) + "]", std::to_string(c.num_heads[s]),
             "a divisor of the stage width " + std::to_string(c.stage_dim(s)));
  int_in(source, "embed_dim << (stages - 1)", int64_t(c.embed_dim) << (c.stages() - 1), 1, 8192);
  real_in(source, "ln_eps", c.ln_eps, 0, 0.1, true);
  real_in(source, "shift_mask_value", c.shift_mask_value, -1e4, -1, false);
  int_in(source, "uper_channels", c.uper_channels, 1, 2048);
  list_in(source, "uper_pool_scales", c.uper_pool_scales, 0, 8, 1, 64);
  int_in(source, "randla_in_c", c.randla_in_c, 9, 9);  // xyz, angles, normals
  int_in(source, "randla_fc0_out", c.randla_fc0_out, 1, 1024);
  int_in(source, "randla_k", c.randla_k, 1, 64);
  list_in(source, "randla_d_out", c.randla_d_out, 1, 8, 2, 2048);
  for (size_t i = 0; i < c.randla_d_out.size(); ++i)
    if (c.randla_d_out[i] % 2) refuse(source, "randla_d_out[" + std::to_string(i) + "]", std::to_string(c.randla_d_out[i]), "an even integer");
  list_in(source, "randla_sub_ratio", c.randla_sub_ratio, c.randla_d_out.size(), c.randla_d_out.size(), 1, 64);
  real_in(source, "randla_bn_eps", c.randla_bn_eps, 0, 0.1, true);
  real_in(source, "randla_leaky_slope", c.randla_leaky_slope, 0, 1, false);
  int_in(source, "head_hidden", c.head_hidden, 1, 4096);
  int_in(source, "n_points", c.n_points, 1, 1 << 20);
  int64_t level = c.n_points;  // every RandLA level keeps at least one point
  for (size_t i = 0; i < c.randla_sub_ratio.size(); ++i) level /= c.randla_sub_ratio[i];
  if (level < 1) refuse(source, "n_points", std::to_string(c.n_points), "at least the product of 'randla_sub_ratio'");
  int_in(source, "n_kps", c.n_kps, 1, 64);
  int_in(source, "n_classes", c.n_classes, 2, 256);
  // Pre/post-processing: units are metres; LineMod 0.001 m per depth unit, YCB 0.0001.
  real_in(source, "depth_to_m", c.depth_to_m, 0, 1, true, " (metres per depth unit)");
  real_in(source, "fill_max_depth", c.fill_max_depth, 0, 100, true, " (metres)");
  real_in(source, "meanshift_bw", c.meanshift_bw, 1e-4, 1, false, " (metres)");
  int_in(source, "meanshift_max_iter", c.meanshift_max_iter, 1, 10000);
  int_in(source, "normal_kernel", c.normal_kernel, 1, 31);
  int_in(source, "normal_dist_thr", c.normal_dist_thr, 1, 65535);
  int_in(source, "normal_diff_thr", c.normal_diff_thr, 1, 65535);
  int_in(source, "min_valid_points", c.min_valid_points, 1, 1 << 20);
  if (c.input_camera) {
    const InputCamera& k = *c.input_camera;
    real_in(source, "input_camera.fx", k.fx, 1, 1e5, false, " (pixels)");
    real_in(source, "input_camera.fy", k.fy, 1, 1e5, false, " (pixels)");
    real_in(source, "input_camera.cx", k.cx, -1e5, 1e5, false, " (pixels)");
    real_in(source, "input_camera.cy", k.cy, -1e5, 1e5, false, " (pixels)");
    int_in(source, "input_camera.frame_width", k.frame_width, c.img_w, 16384);
    int_in(source, "input_camera.frame_height", k.frame_height, c.img_h, 16384);
    if (!k.window && (k.frame_width != c.img_w || k.frame_height != c.img_h))
      refuse(source, "input_camera", std::to_string(k.frame_width) + "x" + std::to_string(k.frame_height) + " frames",
             "the input size " + std::to_string(c.img_w) + "x" + std::to_string(c.img_h) + " for a whole-frame model (window false)");
  }
}

void validate_model_objects(const std::vector<ObjectInfo>& objects, const ModelConfig& c, const std::string& source) {
  if (objects.empty()) refuse(source, "objects", "[]", "at least one object");
  std::set<int> classes, ids;
  for (size_t i = 0; i < objects.size(); ++i) {
    const ObjectInfo& o = objects[i];
    const std::string at = "objects[" + std::to_string(i) + "].";
    if (o.name.empty()) refuse(source, at + "name", "\"\"", "a non-empty string");
    for (char ch : o.name)
      if (static_cast<unsigned char>(ch) < 0x20) refuse(source, at + "name", "a string with control characters", "printable text");
    const std::string obj = "objects[" + std::to_string(i) + "] ('" + o.name + "').";
    int_in(source, obj + "id", o.id, 1, 1000000);
    int_in(source, obj + "class_index", o.class_index, 1, c.n_classes - 1);
    if (!classes.insert(o.class_index).second)
      refuse(source, obj + "class_index", std::to_string(o.class_index), "one object per class");
    if (!ids.insert(o.id).second) refuse(source, obj + "id", std::to_string(o.id), "one object per id");
    if (int(o.keypoints.size()) != c.n_kps)
      refuse(source, obj + "keypoints", std::to_string(o.keypoints.size()) + " keypoints",
             std::to_string(c.n_kps) + " keypoints ('n_kps')");
    for (size_t k = 0; k < o.keypoints.size(); ++k) point_in(source, obj + "keypoints[" + std::to_string(k) + "]", o.keypoints[k]);
    point_in(source, obj + "center", o.center);
    real_in(source, obj + "diameter", o.diameter, 0, 10, true, " (metres)");
    real_in(source, obj + "radius", o.radius, 0, 10, false, " (metres; 0 = none)");
  }
}

}  // namespace vkpose
