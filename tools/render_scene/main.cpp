// render_scene: a synthetic depth frame of a PLY mesh (mm) for tests and the example.
//   render_scene --mesh M.ply --obj-id ID --camera fx,fy,cx,cy|K.json --size WxH
//                --R r00,...,r22 --t tx,ty,tz (mm, model -> camera) --out DIR
//                [--floor auto|nx,ny,nz,offset] [--distractor MESH.ply,ID,ax,ay,az,tx,ty,tz]...
//                [--noise SIGMA_MM] [--dropout FRACTION] [--holes N] [--max-depth MM] [--seed S]
// Writes DIR/depth.png (uint16 mm), DIR/scene_gt.json (BOP: {"0": [{cam_R_m2c, cam_t_m2c,
// obj_id}, ...]}, target first, then distractors) and DIR/camera.json.
#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "src/io/camera.h"
#include "src/io/depth_image.h"
#include "src/io/depth_render.h"
#include "src/io/ply_mesh.h"

namespace {

using vkpose::Error;

std::vector<double> numbers(const std::string& s, size_t n, const std::string& what) {
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      v.push_back(std::stod(item));
    } catch (const std::exception&) {
      throw Error(what + ": '" + item + "' is not a number");
    }
  }
  if (v.size() != n) throw Error(what + ": expected " + std::to_string(n) + " comma-separated numbers");
  return v;
}

struct Object {
  std::unique_ptr<vkpose::Mesh> mesh;
  int id = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// The plane perpendicular to the target's model +z axis that touches its lowest point along that
// axis (the object stands on it), like the golden scenes of weights_converter/verification/make_golden.py.
vkpose::Plane floor_under(const Object& o) {
  vkpose::Plane p;
  p.normal = o.R.col(2);
  double lo = std::numeric_limits<double>::infinity();
  for (const auto& v : o.mesh->vertices) lo = std::min(lo, p.normal.dot(o.R * v + o.t));
  p.offset = lo;
  return p;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw Error(path + ": cannot write");
}

std::string gt_entry(const Object& o) {
  std::ostringstream s;
  s.precision(17);
  s << "{\"cam_R_m2c\": [";
  for (int i = 0; i < 9; ++i) s << (i ? ", " : "") << o.R(i / 3, i % 3);
  s << "], \"cam_t_m2c\": [" << o.t(0) << ", " << o.t(1) << ", " << o.t(2) << "], \"obj_id\": " << o.id << "}";
  return s.str();
}

int run(const std::vector<std::string>& args) {
  std::string mesh, camera, size, out, floor;
  std::vector<std::string> distractors;
  Object target;
  vkpose::SensorNoise noise;
  std::vector<double> R = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t = {0, 0, 1000};
  for (size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw Error("option '" + args[i] + "' needs a value");
      return args[++i];
    };
    const std::string& a = args[i];
    if (a == "--mesh") mesh = value();
    else if (a == "--obj-id") target.id = std::stoi(value());
    else if (a == "--camera") camera = value();
    else if (a == "--size") size = value();
    else if (a == "--R") R = numbers(value(), 9, "--R");
    else if (a == "--t") t = numbers(value(), 3, "--t");
    else if (a == "--out") out = value();
    else if (a == "--floor") floor = value();
    else if (a == "--distractor") distractors.push_back(value());
    else if (a == "--noise") noise.sigma = std::stod(value());
    else if (a == "--dropout") noise.dropout = std::stod(value());
    else if (a == "--holes") noise.holes = std::stoi(value());
    else if (a == "--max-depth") noise.max_depth = std::stod(value());
    else if (a == "--seed") noise.seed = uint32_t(std::stoul(value()));
    else throw Error("unknown option '" + a + "'");
  }
  if (mesh.empty() || camera.empty() || out.empty()) throw Error("needs --mesh, --camera and --out");
  vkpose::CameraIntrinsics cam = vkpose::parse_camera(camera);
  if (!size.empty()) {
    const auto x = size.find('x');
    if (x == std::string::npos) throw Error("--size must be WxH");
    cam.width = std::stoi(size.substr(0, x));
    cam.height = std::stoi(size.substr(x + 1));
  }
  if (cam.width <= 0 || cam.height <= 0) throw Error("image size unknown: pass --size WxH");
  target.mesh = std::make_unique<vkpose::Mesh>(vkpose::read_ply(mesh));
  for (int i = 0; i < 9; ++i) target.R(i / 3, i % 3) = R[i];
  target.t = {t[0], t[1], t[2]};
  std::vector<Object> objects;
  objects.push_back(std::move(target));
  for (const std::string& d : distractors) {
    const auto comma = d.find(',');
    if (comma == std::string::npos) throw Error("--distractor MESH.ply,ID,ax,ay,az,tx,ty,tz");
    const auto v = numbers(d.substr(comma + 1), 7, "--distractor " + d);
    Object o;
    o.mesh = std::make_unique<vkpose::Mesh>(vkpose::read_ply(d.substr(0, comma)));
    o.id = int(v[0]);
    o.R = (Eigen::AngleAxisd(v[3] * M_PI / 180, Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(v[2] * M_PI / 180, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(v[1] * M_PI / 180, Eigen::Vector3d::UnitX())).toRotationMatrix();
    o.t = {v[4], v[5], v[6]};
    objects.push_back(std::move(o));
  }
  std::unique_ptr<vkpose::Plane> plane;
  if (floor == "auto") plane = std::make_unique<vkpose::Plane>(floor_under(objects[0]));
  else if (!floor.empty()) {
    const auto v = numbers(floor, 4, "--floor");
    plane = std::make_unique<vkpose::Plane>(vkpose::Plane{Eigen::Vector3d(v[0], v[1], v[2]).normalized(), v[3]});
  }
  std::vector<vkpose::PosedMesh> posed;
  for (const Object& o : objects) posed.push_back({o.mesh.get(), o.R, o.t});
  const vkpose::DepthImage depth = vkpose::render_depth(cam, posed, plane.get(), noise);

  std::filesystem::create_directories(out);
  vkpose::write_depth_png(out + "/depth.png", depth);
  std::string gt = "{\"0\": [";
  for (size_t i = 0; i < objects.size(); ++i) gt += (i ? ", " : "") + gt_entry(objects[i]);
  write_text(out + "/scene_gt.json", gt + "]}\n");
  std::ostringstream c;
  c.precision(17);
  c << "{\"fx\": " << cam.fx << ", \"fy\": " << cam.fy << ", \"cx\": " << cam.cx << ", \"cy\": " << cam.cy
    << ", \"width\": " << cam.width << ", \"height\": " << cam.height << ", \"depth_scale\": 1.0}\n";
  write_text(out + "/camera.json", c.str());
  size_t valid = 0;
  for (uint16_t v : depth.data) valid += v > 0;
  std::printf("%s: %dx%d, %zu valid pixels, %zu objects\n", out.c_str(), depth.width, depth.height, valid, objects.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_scene: error: %s\n", e.what());
    return 1;
  }
}
