#include "models/format/model_weights.h"

#include <set>
#include <sstream>

#include "core/error.h"
#include "core/json.h"
#include "models/format/model_validation.h"

namespace vkpose {
namespace {

// A JSON integer that fits an int (the ranges are validate_model_config's).
int int32(const Json& v, const std::string& what) {
  const int64_t i = v.integer(what);
  if (i < INT32_MIN || i > INT32_MAX) throw InputError(what + ": " + std::to_string(i) + " does not fit a 32-bit integer");
  return int(i);
}

std::vector<int> ints(const Json& j, const std::string& what) {
  std::vector<int> out;
  for (const Json& v : j.array(what)) out.push_back(int32(v, what));
  return out;
}

}  // namespace

ModelConfig parse_model_config(const std::string& text, const std::string& source) {
  const Json j = Json::parse(text, source);
  ModelConfig c;
  auto key = [&](const char* k) -> const Json& {
    try {
      return j.at(k);
    } catch (const Error&) {
      throw InputError(source + ": configuration has no '" + k + "'");
    }
  };
  auto i = [&](const char* k) { return int32(key(k), source + " '" + k + "'"); };
  auto d = [&](const char* k) { return key(k).number(source + " '" + k + "'"); };
  auto v = [&](const char* k) { return ints(key(k), source + " '" + k + "'"); };
  c.name = key("name").string();
  c.dataset = key("dataset").string();
  c.img_h = i("img_h"), c.img_w = i("img_w");
  c.in_chans = i("in_chans"), c.patch_size = i("patch_size"), c.embed_dim = i("embed_dim");
  c.window_size = i("window_size"), c.mlp_ratio = i("mlp_ratio");
  c.depths = v("depths"), c.num_heads = v("num_heads");
  c.ln_eps = float(d("ln_eps")), c.shift_mask_value = float(d("shift_mask_value"));
  c.uper_channels = i("uper_channels"), c.uper_pool_scales = v("uper_pool_scales");
  c.randla_in_c = i("randla_in_c"), c.randla_fc0_out = i("randla_fc0_out"), c.randla_k = i("randla_k");
  c.randla_d_out = v("randla_d_out"), c.randla_sub_ratio = v("randla_sub_ratio");
  c.randla_bn_eps = float(d("randla_bn_eps")), c.randla_leaky_slope = float(d("randla_leaky_slope"));
  c.head_hidden = i("head_hidden"), c.n_points = i("n_points"), c.n_kps = i("n_kps"), c.n_classes = i("n_classes");
  c.depth_to_m = d("depth_to_m"), c.fill_max_depth = d("fill_max_depth"), c.meanshift_bw = d("meanshift_bw");
  c.normal_kernel = i("normal_kernel"), c.normal_dist_thr = i("normal_dist_thr"), c.normal_diff_thr = i("normal_diff_thr");
  c.min_valid_points = i("min_valid_points"), c.meanshift_max_iter = i("meanshift_max_iter");
  c.image_modality = key("image_modality").string();
  if (j.has("input_camera")) {
    const Json& k = j.at("input_camera");
    const std::string what = source + " 'input_camera'";
    auto num = [&](const char* f) { return k.at(f, what).number(what + " '" + f + "'"); };
    InputCamera cam;
    cam.fx = num("fx"), cam.fy = num("fy"), cam.cx = num("cx"), cam.cy = num("cy");
    cam.frame_width = int32(k.at("frame_width", what), what + " 'frame_width'");
    cam.frame_height = int32(k.at("frame_height", what), what + " 'frame_height'");
    cam.window = k.at("window", what).boolean(what + " 'window'");
    c.input_camera = cam;
  }
  validate_model_config(c, source);
  return c;
}

std::map<std::string, Shape> expected_tensors(const ModelConfig& c) {
  std::map<std::string, Shape> t;
  auto linear = [&](const std::string& p, int64_t in, int64_t out, bool bias) {
    t[p + ".weight"] = {in, out};
    if (bias) t[p + ".bias"] = {out};
  };
  auto conv = [&](const std::string& p, int64_t k, int64_t in, int64_t out) {
    t[p + ".weight"] = {k, k, in, out};
    t[p + ".bias"] = {out};
  };
  auto norm = [&](const std::string& p, int64_t ch) {
    t[p + ".weight"] = {ch};
    t[p + ".bias"] = {ch};
  };
  // Swin-T backbone
  const std::string sw = "swin_ffb.";
  conv(sw + "patch_embed.projection", c.patch_size, c.in_chans, c.embed_dim);
  norm(sw + "patch_embed.norm", c.embed_dim);
  const int64_t table = int64_t(2 * c.window_size - 1) * (2 * c.window_size - 1);
  for (int s = 0; s < c.stages(); ++s) {
    const int64_t C = c.stage_dim(s);
    for (int b = 0; b < c.depths[s]; ++b) {
      const std::string p = sw + "stages." + std::to_string(s) + ".blocks." + std::to_string(b) + ".";
      norm(p + "norm1", C);
      t[p + "attn.w_msa.relative_position_bias_table"] = {table, c.num_heads[s]};
      linear(p + "attn.w_msa.qkv", C, 3 * C, true);
      linear(p + "attn.w_msa.proj", C, C, true);
      norm(p + "norm2", C);
      linear(p + "ffn.layers.0.0", C, c.mlp_ratio * C, true);
      linear(p + "ffn.layers.1", c.mlp_ratio * C, C, true);
    }
    if (s + 1 < c.stages()) {
      const std::string p = sw + "stages." + std::to_string(s) + ".downsample.";
      norm(p + "norm", 4 * C);
      linear(p + "reduction", 4 * C, 2 * C, false);
    }
    norm(sw + "norm" + std::to_string(s), C);
  }
  // UPerHead
  const int64_t ch = c.uper_channels, top = c.stage_dim(c.stages() - 1);
  for (size_t i = 0; i < c.uper_pool_scales.size(); ++i) linear("psp_head.psp_modules." + std::to_string(i) + ".1.conv", top, ch, true);
  conv("psp_head.bottleneck.conv", 3, top + int64_t(c.uper_pool_scales.size()) * ch, ch);
  for (int s = 0; s + 1 < c.stages(); ++s) {
    linear("psp_head.lateral_convs." + std::to_string(s) + ".conv", c.stage_dim(s), ch, true);
    conv("psp_head.fpn_convs." + std::to_string(s) + ".conv", 3, ch, ch);
  }
  conv("psp_head.fpn_bottleneck.conv", 3, int64_t(c.stages()) * ch, ch);
  // RandLA-Net (BatchNorm folded: every conv has a bias; the attention fc has none)
  linear("rndla_pre_stages.conv", c.randla_in_c, c.randla_fc0_out, true);
  int64_t d_in = c.randla_fc0_out;
  std::vector<int64_t> enc_out;
  for (size_t i = 0; i < c.randla_d_out.size(); ++i) {
    const int64_t d = c.randla_d_out[i];
    const std::string p = "rndla_ds_stages." + std::to_string(i) + ".";
    linear(p + "mlp1.conv", d_in, d / 2, true);
    linear(p + "lfa.mlp1.conv", 10, d / 2, true);
    linear(p + "lfa.att_pooling_1.fc", d, d, false);
    linear(p + "lfa.att_pooling_1.mlp.conv", d, d / 2, true);
    linear(p + "lfa.mlp2.conv", d / 2, d / 2, true);
    linear(p + "lfa.att_pooling_2.fc", d, d, false);
    linear(p + "lfa.att_pooling_2.mlp.conv", d, d, true);
    linear(p + "mlp2.conv", d, 2 * d, true);
    linear(p + "shortcut.conv", d_in, 2 * d, true);
    d_in = 2 * d;
    enc_out.push_back(2 * d);
  }
  const int L = int(c.randla_d_out.size());
  int64_t prev = enc_out.back();
  for (int j = 0; j < L; ++j) {
    const int64_t skip = enc_out[std::max(L - 2 - j, 0)];
    linear("rndla_up_stages." + std::to_string(j) + ".conv", prev + skip, skip, true);
    prev = skip;
  }
  // heads
  const std::pair<const char*, int64_t> heads[] = {
      {"rgbd_seg_layer", c.n_classes}, {"ctr_ofst_layer", 3}, {"kp_ofst_layer", 3 * int64_t(c.n_kps)}};
  for (const auto& [name, out] : heads) {
    int64_t in = c.fused_dim();
    for (int l = 0; l < 3; ++l) {
      linear(std::string(name) + "." + std::to_string(l) + ".conv", in, c.head_hidden, true);
      in = c.head_hidden;
    }
    linear(std::string(name) + ".3.conv", in, out, true);
  }
  return t;
}

std::string surface_points_tensor(int class_index) { return "surface." + std::to_string(class_index) + ".points"; }
std::string surface_normals_tensor(int class_index) { return "surface." + std::to_string(class_index) + ".normals"; }

bool ModelWeights::has_surface(int class_index) const { return file_->has(surface_points_tensor(class_index)); }

namespace {

// The optional surface tensors of each object: both or neither, F32 [M, 3] with M in
// [64, 65536]. Returns their names.
std::set<std::string> check_surfaces(const TensorFile& f, const std::vector<ObjectInfo>& objects, const std::string& path) {
  std::set<std::string> names;
  for (const ObjectInfo& o : objects) {
    const std::string p = surface_points_tensor(o.class_index), n = surface_normals_tensor(o.class_index);
    if (!f.has(p) && !f.has(n)) continue;
    if (!f.has(p) || !f.has(n))
      throw InputError(path + ": object '" + o.name + "' has only one of " + p + " and " + n);
    const FileTensor& tp = f.get(p);
    const FileTensor& tn = f.get(n);
    for (const FileTensor* t : {&tp, &tn})
      if (t->dtype != FileDType::F32 || t->shape.size() != 2 || t->shape[1] != 3 || t->shape[0] < 64 || t->shape[0] > 65536)
        throw InputError(path + ": " + t->name + " is " + t->describe() + ", expected F32[M,3] with M in [64, 65536]");
    if (tp.shape != tn.shape)
      throw InputError(path + ": " + p + " is " + tp.describe() + " but " + n + " is " + tn.describe());
    names.insert(p), names.insert(n);
  }
  return names;
}

}  // namespace

ModelWeights ModelWeights::load(const std::string& path) {
  ModelWeights w;
  w.file_ = TensorFile::open(path);
  const TensorFile& f = *w.file_;
  if (f.metadata("vkpose.format") != "1")
    throw InputError(path + ": weights format version '" + f.metadata("vkpose.format") + "' is not supported (expected 1)");
  w.config_ = parse_model_config(f.metadata("vkpose.config"), path + " vkpose.config");
  const ModelConfig& c = w.config_;

  const Json names = Json::parse(f.metadata("vkpose.class_names"), path + " vkpose.class_names");
  for (const Json& n : names.array(path + " vkpose.class_names")) w.class_names_.push_back(n.string());
  if (int(w.class_names_.size()) != c.n_classes)
    throw InputError(path + ": " + std::to_string(w.class_names_.size()) + " class names for a " + std::to_string(c.n_classes) +
                "-class model");
  const Json objects = Json::parse(f.metadata("vkpose.objects"), path + " vkpose.objects");
  for (const Json& o : objects.array(path + " vkpose.objects")) {
    ObjectInfo info;
    const std::string what = path + " vkpose.objects";
    info.name = o.at("name", what).string(what);
    info.id = int32(o.at("id", what), what + " id");
    info.class_index = int32(o.at("class_index", what), what + " class_index");
    for (const Json& k : o.at("keypoints", what).array(what)) {
      auto p = k.numbers(what);
      if (p.size() != 3) throw InputError(what + ": keypoint of object '" + info.name + "' is not 3-D");
      info.keypoints.push_back({p[0], p[1], p[2]});
    }
    auto ctr = o.at("center", what).numbers(what);
    if (ctr.size() != 3) throw InputError(what + ": centre of object '" + info.name + "' is not 3-D");
    info.center = {ctr[0], ctr[1], ctr[2]};
    info.diameter = o.at("diameter", what).number(what);
    info.symmetric = o.at("symmetric", what).boolean(what);
    if (o.has("radius") && !o.at("radius", what).is_null()) info.radius = o.at("radius", what).number(what);
    w.objects_.push_back(std::move(info));
  }
  validate_model_objects(w.objects_, c, path + " vkpose.objects");
  if (f.metadata().count("vkpose.source_sha256")) w.sha256_ = f.metadata("vkpose.source_sha256");

  // Every expected tensor present with its shape and a float dtype; nothing else but the
  // objects' surfaces.
  const auto expected = expected_tensors(c);
  const std::set<std::string> surfaces = check_surfaces(f, w.objects_, path);
  std::string problems;
  int n_problems = 0;
  for (const auto& [name, shape] : expected) {
    if (!f.has(name)) {
      problems += "\n  missing " + name + " " + shape_str(shape);
      ++n_problems;
      continue;
    }
    const FileTensor& t = f.get(name);
    if (t.shape != shape || (t.dtype != FileDType::F32 && t.dtype != FileDType::F16)) {
      problems += "\n  " + name + " is " + t.describe() + ", expected F32" + shape_str(shape);
      ++n_problems;
    }
  }
  for (const FileTensor& t : f.tensors())
    if (!expected.count(t.name) && !surfaces.count(t.name)) {
      problems += "\n  unexpected " + t.name + " " + t.describe();
      ++n_problems;
    }
  if (n_problems)
    throw InputError(path + ": " + std::to_string(n_problems) + " tensor(s) do not match the '" + c.name +
                "' configuration (" + std::to_string(c.n_classes) + " classes):" + problems);
  f.check_finite();
  return w;
}

uint64_t ModelWeights::parameter_count() const {
  uint64_t n = 0;
  for (const FileTensor& t : file_->tensors()) n += uint64_t(t.numel());
  return n;
}

std::string ModelWeights::summary() const {
  std::ostringstream s;
  const ModelConfig& c = config_;
  s << "weights " << path() << "\n  config '" << c.name << "' (" << c.dataset << "), input " << c.img_h << "x" << c.img_w
    << ", " << c.n_points << " points, " << c.n_classes << " classes, " << c.n_kps << " keypoints\n  Swin embed "
    << c.embed_dim << ", depths";
  for (int d : c.depths) s << " " << d;
  s << ", UPer " << c.uper_channels << " channels; RandLA d_out";
  for (int d : c.randla_d_out) s << " " << d;
  s << "\n  " << tensor_count() << " tensors, " << parameter_count() << " parameters (BatchNorm folded)\n  objects:";
  for (const ObjectInfo& o : objects_) s << " " << o.name << " (id " << o.id << ", d = " << o.diameter * 1000 << " mm"
                                         << (o.symmetric ? ", symmetric" : "") << ")";
  s << "\n";
  if (!sha256_.empty()) s << "  source sha256 " << sha256_ << "\n";
  return s.str();
}

}  // namespace vkpose
