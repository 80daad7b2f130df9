#include "src/io/bop_dataset.h"

#include <cstdlib>

#include "core/error.h"
#include "core/json.h"

namespace vkpose {
namespace {

int parse_int_key(const std::string& key, const std::string& path) {
  char* end = nullptr;
  const long v = std::strtol(key.c_str(), &end, 10);
  if (key.empty() || *end != 0) throw InputError(path + ": key '" + key + "' is not an integer id");
  return int(v);
}

Eigen::Matrix3d matrix3(const Json& j, const std::string& what) {
  auto v = j.numbers(what);
  if (v.size() != 9) throw InputError(what + ": expected 9 numbers (row-major 3x3), got " + std::to_string(v.size()));
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = v[r * 3 + c];
  return m;
}

Eigen::Vector3d vector3(const Json& j, const std::string& what) {
  auto v = j.numbers(what);
  if (v.size() != 3) throw InputError(what + ": expected 3 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

}  // namespace

std::map<int, std::vector<BopGt>> read_scene_gt(const std::string& path) {
  std::map<int, std::vector<BopGt>> out;
  const Json root = Json::parse_file(path);
  for (const auto& [key, list] : root.object(path)) {
    const std::string what = path + " [" + key + "]";
    auto& im = out[parse_int_key(key, path)];
    for (const Json& g : list.array(what)) {
      BopGt gt;
      gt.obj_id = int(g.at("obj_id", what).integer(what + " obj_id"));
      gt.R = matrix3(g.at("cam_R_m2c", what), what + " cam_R_m2c");
      gt.t = vector3(g.at("cam_t_m2c", what), what + " cam_t_m2c");
      im.push_back(gt);
    }
  }
  return out;
}

std::map<int, BopCamera> read_scene_camera(const std::string& path) {
  std::map<int, BopCamera> out;
  const Json root = Json::parse_file(path);
  for (const auto& [key, c] : root.object(path)) {
    const std::string what = path + " [" + key + "]";
    BopCamera cam;
    cam.K = matrix3(c.at("cam_K", what), what + " cam_K");
    if (c.has("depth_scale")) cam.depth_scale = c.at("depth_scale", what).number(what + " depth_scale");
    out[parse_int_key(key, path)] = cam;
  }
  return out;
}

std::map<int, std::vector<double>> read_scene_gt_visib_fract(const std::string& path) {
  std::map<int, std::vector<double>> out;
  const Json root = Json::parse_file(path);
  for (const auto& [key, list] : root.object(path)) {
    auto& im = out[parse_int_key(key, path)];
    for (const Json& g : list.array(path)) im.push_back(g.at("visib_fract", path + " [" + key + "]").number(path + " [" + key + "] visib_fract"));
  }
  return out;
}

std::map<int, BopModelInfo> read_models_info(const std::string& path) {
  std::map<int, BopModelInfo> out;
  const Json root = Json::parse_file(path);
  for (const auto& [key, m] : root.object(path)) {
    const std::string what = path + " [" + key + "]";
    BopModelInfo info;
    info.diameter = m.at("diameter", what).number(what + " diameter");
    if (m.has("symmetries_discrete"))
      for (const Json& s : m.at("symmetries_discrete", what).array(what)) {
        auto v = s.numbers(what + " symmetries_discrete");
        if (v.size() != 16) throw InputError(what + ": a discrete symmetry must be 16 numbers (4x4 row-major)");
        BopSymmetry sym;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) sym.R(r, c) = v[r * 4 + c];
          sym.t(r) = v[r * 4 + 3];
        }
        info.symmetries_discrete.push_back(sym);
      }
    if (m.has("symmetries_continuous"))
      for (const Json& s : m.at("symmetries_continuous", what).array(what)) {
        BopContinuousSymmetry sym;
        sym.axis = vector3(s.at("axis", what), what + " axis");
        sym.offset = vector3(s.at("offset", what), what + " offset");
        info.symmetries_continuous.push_back(sym);
      }
    out[parse_int_key(key, path)] = info;
  }
  return out;
}

std::vector<BopTarget> read_targets(const std::string& path) {
  std::vector<BopTarget> out;
  const Json root = Json::parse_file(path);
  for (const Json& t : root.array(path)) {
    BopTarget b;
    b.scene_id = int(t.at("scene_id", path).integer(path + " scene_id"));
    b.im_id = int(t.at("im_id", path).integer(path + " im_id"));
    b.obj_id = int(t.at("obj_id", path).integer(path + " obj_id"));
    b.inst_count = int(t.at("inst_count", path).integer(path + " inst_count"));
    out.push_back(b);
  }
  return out;
}

}  // namespace vkpose
