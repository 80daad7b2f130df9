#include "src/io/camera.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/json.h"
#include "core/numbers.h"

namespace vkpose {
void validate_intrinsics(const CameraIntrinsics& c, const std::string& what) {
  for (auto [name, v] : {std::pair{"fx", c.fx}, {"fy", c.fy}})
    if (!(v >= 1 && v <= 1e5))
      throw InputError(what + ": camera focal length " + name + " = " + format_number(v) + ", allowed: [1, 100000] pixels");
  for (auto [name, v] : {std::pair{"cx", c.cx}, {"cy", c.cy}})
    if (!(v >= -1e5 && v <= 1e5))
      throw InputError(what + ": camera principal point " + name + " = " + format_number(v) + ", allowed: [-100000, 100000] pixels");
}

CameraIntrinsics parse_camera(const std::string& spec) {
  CameraIntrinsics c;
  std::error_code ec;  // a name too long for a path is not a file either (no filesystem_error)
  if (!std::filesystem::exists(spec, ec)) {
    // "fx,fy,cx,cy"
    std::vector<double> v;
    std::stringstream ss(spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
      double x;
      if (!parse_decimal(item, &x))
        throw InputError("camera '" + spec + "': neither a file nor 'fx,fy,cx,cy' (bad number '" + item + "')");
      v.push_back(x);
    }
    if (!spec.empty() && spec.back() == ',') throw InputError("camera '" + spec + "': trailing comma (expected 'fx,fy,cx,cy')");
    if (v.size() != 4) throw InputError("camera '" + spec + "': neither a file nor 'fx,fy,cx,cy' (4 numbers)");
    c.fx = v[0], c.fy = v[1], c.cx = v[2], c.cy = v[3];
    validate_intrinsics(c, "camera '" + spec + "'");
    return c;
  }
  const Json j = Json::parse_file(spec);
  if (!j.is_object()) throw InputError(spec + ": camera JSON is not an object");
  if (j.has("cam_K")) {
    auto k = j.at("cam_K").numbers(spec + " cam_K");
    if (k.size() != 9) throw InputError(spec + ": cam_K must have 9 numbers");
    c.fx = k[0], c.fy = k[4], c.cx = k[2], c.cy = k[5];
  } else {
    for (const char* key : {"fx", "fy", "cx", "cy"})
      if (!j.has(key)) throw InputError(spec + ": camera JSON lacks '" + key + "'");
    c.fx = j.at("fx").number(spec + " fx");
    c.fy = j.at("fy").number(spec + " fy");
    c.cx = j.at("cx").number(spec + " cx");
    c.cy = j.at("cy").number(spec + " cy");
  }
  if (j.has("width")) c.width = int(j.at("width").integer(spec + " width"));
  if (j.has("height")) c.height = int(j.at("height").integer(spec + " height"));
  validate_intrinsics(c, spec);
  return c;
}

}  // namespace vkpose
