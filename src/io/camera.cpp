#include "src/io/camera.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <vector>

#include "engine/error.h"
#include "src/json.h"

namespace vkpose {
namespace {

void check(const CameraIntrinsics& c, const std::string& what) {
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) ||
      !std::isfinite(c.cy))
    throw Error(what + ": camera focal lengths must be positive and all intrinsics finite");
}

}  // namespace

CameraIntrinsics parse_camera(const std::string& spec) {
  CameraIntrinsics c;
  if (!std::filesystem::exists(spec)) {
    // "fx,fy,cx,cy"
    std::vector<double> v;
    std::stringstream ss(spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      if (item.empty() || end == item.c_str() || *end != 0)
        throw Error("camera '" + spec + "': neither a file nor 'fx,fy,cx,cy' (bad number '" + item + "')");
      v.push_back(x);
    }
    if (v.size() != 4) throw Error("camera '" + spec + "': neither a file nor 'fx,fy,cx,cy' (4 numbers)");
    c.fx = v[0], c.fy = v[1], c.cx = v[2], c.cy = v[3];
    check(c, "camera '" + spec + "'");
    return c;
  }
  const Json j = Json::parse_file(spec);
  if (!j.is_object()) throw Error(spec + ": camera JSON is not an object");
  if (j.has("cam_K")) {
    auto k = j.at("cam_K").numbers(spec + " cam_K");
    if (k.size() != 9) throw Error(spec + ": cam_K must have 9 numbers");
    c.fx = k[0], c.fy = k[4], c.cx = k[2], c.cy = k[5];
  } else {
    for (const char* key : {"fx", "fy", "cx", "cy"})
      if (!j.has(key)) throw Error(spec + ": camera JSON lacks '" + key + "'");
    c.fx = j.at("fx").number(spec + " fx");
    c.fy = j.at("fy").number(spec + " fy");
    c.cx = j.at("cx").number(spec + " cx");
    c.cy = j.at("cy").number(spec + " cy");
  }
  if (j.has("width")) c.width = int(j.at("width").integer(spec + " width"));
  if (j.has("height")) c.height = int(j.at("height").integer(spec + " height"));
  check(c, spec);
  return c;
}

}  // namespace vkpose
