// Hole filling and back-projection (CPU) and normals / angles / the angle image (GPU) on real
// sensor depth (tests/data: Kinect v1, a stereo rig, the YCB-Video Xtion, a RealSense SR300)
// against the Python reference (tests/reference_preprocess.py, run here on the same frame).
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "engine/graph.h"
#include "src/preprocess/back_projection.h"
#include "src/preprocess/depth_fill.h"
#include "models/preprocess/preprocess_graph.h"
#include "models/preprocess/preprocess_ops.h"
#include "tests/normals_graph.h"
#include "tests/test_data.h"
#include "tests/vk_test.h"

namespace vkpose::test {
namespace {

struct Frame {
  std::string name, png, unit;  // unit: "mm", "0.1mm" or metres per raw unit
  double fx, fy, cx, cy;        // tests/data/cameras.json
};

const Frame kFrames[] = {
    {"kinect_milk", "real/pcl_kinect_milk_scene/depth_mm.png", "mm", 525.0, 525.0, 319.5, 239.5},
    {"stereo_mug", "real/pcl_stereo_table_mug/depth_0p1mm.png", "0.1mm", 964.3587, 964.3586, 319.8071, 223.3641},
    {"ycbv_000001", "ycbv/real_frames/000001-depth.png", "0.1mm", 1066.778, 1067.487, 312.9869, 241.3109},
    {"sr300_castle_0", "real/visp_castle_sr300/depth_raw_0000.png", "0.000124986647", 476.053619, 476.053497, 311.484558,
     246.283234},
    {"sr300_castle_29", "real/visp_castle_sr300/depth_raw_0029.png", "0.000124986647", 476.053619, 476.053497, 311.484558,
     246.283234},
};

template <class T>
std::vector<T> read_raw(const std::string& path, size_t n) {
  std::ifstream f(path, std::ios::binary);
  std::vector<T> v(n);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
  if (!f) ADD_FAILURE() << path << ": short or missing";
  return v;
}

void PrintTo(const Frame& f, std::ostream* os) { *os << f.name; }

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

class PreprocessReal : public VkTest, public ::testing::WithParamInterface<Frame> {};

TEST_P(PreprocessReal, MatchesTheReference) {
  const Frame& fr = GetParam();
  const std::string png = test_data_dir() + "/" + fr.png;
  const std::string out = ::testing::TempDir() + "vkpose_pre_" + fr.name;
  const std::string cmd = "/usr/bin/python3 " + test_data_dir() + "/../reference_preprocess.py --depth " +
                          png + " --unit " + fr.unit + " --fx " + num(fr.fx) + " --fy " + num(fr.fy) + " --cx " +
                          num(fr.cx) + " --cy " + num(fr.cy) + " --out " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const cv::Mat img = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_16U) << png;
  const int h = img.rows, w = img.cols;
  const size_t n = size_t(h) * w;
  std::vector<uint16_t> raw(img.begin<uint16_t>(), img.end<uint16_t>());

  // Hole filling: the same OpenCV calls, so bit-identical.
  std::vector<float> filled, depth_for_normals;
  float raw_per_mm = 1.f;
  ModelConfig c;
  c.img_h = h, c.img_w = w;
  if (fr.unit == "mm" || fr.unit == "0.1mm") {
    c.dataset = fr.unit == "mm" ? "linemod" : "ycb";
    c.depth_to_m = fr.unit == "mm" ? 1e-3 : 1e-4;
    raw_per_mm = fr.unit == "mm" ? 1.f : 10.f;
    filled = fill_depth(raw, h, w, c);
  } else {
    std::vector<float> m(n);
    for (size_t i = 0; i < n; ++i) m[i] = float(double(raw[i]) * std::stod(fr.unit));
    filled = fill_in_multiscale(m, h, w, 3.f);
  }
  const std::vector<float> want_filled = read_raw<float>(out + "/filled.f32", n);
  int64_t fill_diff = 0;
  double fill_max = 0;
  for (size_t i = 0; i < n; ++i) {
    fill_diff += filled[i] != want_filled[i];
    fill_max = std::max(fill_max, double(std::abs(filled[i] - want_filled[i])));
  }
  EXPECT_EQ(fill_diff, 0) << "filled depth, max |Δ| " << fill_max;

  // Back-projection of every pixel that can be chosen (every valid one): bit-identical to the
  // official float64 formula cast to float32 (numpy, reference_preprocess.py).
  std::vector<int32_t> valid;
  for (size_t i = 0; i < n; ++i)
    if (want_filled[i] > 0) valid.push_back(int32_t(i));
  const double raw_per_m = fr.unit == "mm" ? 1000.0 : fr.unit == "0.1mm" ? 10000.0 : 1.0;
  const std::vector<float> xyz = back_project(want_filled, w, {fr.fx, fr.fy, fr.cx, fr.cy}, raw_per_m, valid);
  const std::vector<float> want_xyz = read_raw<float>(out + "/xyz.f32", 3 * n);
  int64_t xyz_diff = 0;
  for (size_t i = 0; i < valid.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz_diff += xyz[i * 3 + k] != want_xyz[size_t(valid[i]) * 3 + k];
  EXPECT_GT(valid.size(), n / 2) << "the frame should be mostly valid";
  EXPECT_EQ(xyz_diff, 0) << "back-projected coordinates differ from the float64 reference";

  // Normals etc. on the reference's filled depth (in raw units, or mm for the metres frames).
  depth_for_normals = want_filled;
  if (fr.unit != "mm" && fr.unit != "0.1mm")
    for (float& v : depth_for_normals) v = float(uint16_t(int32_t(v * 1000.f)));
  const NormalOutputs got = run_normals(ctx(), depth_for_normals, h, w, float(fr.fx), float(fr.fy), raw_per_mm);
  const std::vector<float> want_n = read_raw<float>(out + "/normals.f32", 3 * n),
                           want_a = read_raw<float>(out + "/angles.f32", 3 * n);
  const std::vector<uint8_t> want_codes = read_raw<uint8_t>(out + "/codes.u8", 3 * n);
  int64_t nd = 0, ad = 0, cd = 0, nonzero = 0;
  double nmax = 0, amax = 0, cmax = 0;
  for (size_t i = 0; i < 3 * n; ++i) {
    nd += got.normals[i] != want_n[i];
    nonzero += want_n[i] != 0.f;
    nmax = std::max(nmax, double(std::abs(got.normals[i] - want_n[i])));
    ad += got.angles[i] != want_a[i];
    amax = std::max(amax, double(std::abs(got.angles[i] - want_a[i])));
    cd += got.image[i] != float(want_codes[i]);
    cmax = std::max(cmax, double(std::abs(got.image[i] - float(want_codes[i]))));
  }
  EXPECT_LE(nmax, 1e-6) << "normals";
  EXPECT_LE(amax, 1e-4) << "angles (deg)";
  EXPECT_LE(cd, int64_t(3 * n / 1000)) << "angle codes";
  EXPECT_LE(cmax, 1.0) << "angle codes";
  EXPECT_GT(nonzero, int64_t(n)) << "the frame should have valid normals";
  std::printf("[ %s ] back-projection: %zu pixels, %lld coordinates differ\n", fr.name.c_str(), valid.size(),
              (long long)xyz_diff);
  std::printf("[ %s ] fill: %lld px differ; normals: %lld of %lld differ (max %.2g, %lld non-zero); angles: %lld "
              "differ (max %.2g deg); codes: %lld differ (max %g)\n",
              fr.name.c_str(), (long long)fill_diff, (long long)nd, (long long)(3 * n), nmax, (long long)nonzero,
              (long long)ad, amax, (long long)cd, cmax);
}

INSTANTIATE_TEST_SUITE_P(Real, PreprocessReal, ::testing::ValuesIn(kFrames),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace vkpose::test
