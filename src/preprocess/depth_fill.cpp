#include "src/preprocess/depth_fill.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace vkpose {
namespace {

cv::Mat cross_kernel(int n) {
  cv::Mat k = cv::Mat::zeros(n, n, CV_8U);
  k.row(n / 2).setTo(1);
  k.col(n / 2).setTo(1);
  return k;
}

// top_mask[r, c] = r >= the first row of column c with img > 0.01 (0 when there is none,
// numpy argmax semantics).
cv::Mat top_mask(const cv::Mat& img) {
  cv::Mat mask(img.size(), CV_8U);
  for (int c = 0; c < img.cols; ++c) {
    int top = 0;
    while (top < img.rows && !(img.at<float>(top, c) > 0.01f)) ++top;
    if (top == img.rows) top = 0;
    for (int r = 0; r < img.rows; ++r) mask.at<uint8_t>(r, c) = r >= top ? 255 : 0;
  }
  return mask;
}

// Explicit float32 loops for everything but the OpenCV filters: numpy compares a float32 array
// with the float32-rounded Python scalar and subtracts in float32, which pins the semantics
// (cv::Mat expressions with double scalars need not).
cv::Mat where_above(const cv::Mat& img, float t) {
  cv::Mat m(img.size(), CV_8U);
  for (int i = 0; i < int(img.total()); ++i) m.at<uint8_t>(i) = img.at<float>(i) > t ? 255 : 0;
  return m;
}

// dst[m] = src[m].
void assign_where(cv::Mat& dst, const cv::Mat& src, const cv::Mat& m) { src.copyTo(dst, m); }

// img[img > 0.01] = max_depth - img (the inversion and its undoing are the same map).
void invert_valid(cv::Mat& img, float max_depth) {
  for (int i = 0; i < int(img.total()); ++i) {
    float& v = img.at<float>(i);
    if (v > 0.01f) v = max_depth - v;
  }
}

}  // namespace

std::vector<float> fill_in_multiscale(const std::vector<float>& depth_m, int h, int w, float max_depth) {
  if (h <= 0 || w <= 0 || depth_m.size() != size_t(h) * size_t(w))
    throw Error("fill_in_multiscale: depth has " + std::to_string(depth_m.size()) + " values, expected " +
                std::to_string(h) + "x" + std::to_string(w));
  const cv::Mat d(h, w, CV_32F, const_cast<float*>(depth_m.data()));
  const cv::Mat full5 = cv::Mat::ones(5, 5, CV_8U), full9 = cv::Mat::ones(9, 9, CV_8U);

  // Invert so that near pixels are large and win the dilations; dilate each depth bin with its
  // own kernel, nearer bins overwrite farther ones.
  cv::Mat s1 = d.clone();
  invert_valid(s1, max_depth);
  auto dilate_bin = [&](float lo, float hi, int k) {  // bin lo < d <= hi
    cv::Mat masked = cv::Mat::zeros(h, w, CV_32F), out;
    for (int i = 0; i < h * w; ++i) {
      const float v = d.at<float>(i);
      if (v > lo && v <= hi) masked.at<float>(i) = s1.at<float>(i);
    }
    cv::dilate(masked, out, cross_kernel(k));
    return out;
  };
  const cv::Mat dfar = dilate_bin(2.0f, INFINITY, 3), dmed = dilate_bin(1.0f, 2.0f, 5),
                dnear = dilate_bin(0.01f, 1.0f, 7);
  cv::Mat s2 = s1.clone();
  assign_where(s2, dfar, where_above(dfar, 0.01f));
  assign_where(s2, dmed, where_above(dmed, 0.01f));
  assign_where(s2, dnear, where_above(dnear, 0.01f));

  cv::Mat s3, blurred;
  cv::morphologyEx(s2, s3, cv::MORPH_CLOSE, full5);
  cv::Mat s4 = s3.clone();
  cv::medianBlur(s3, blurred, 5);
  assign_where(s4, blurred, where_above(s3, 0.01f));

  // Fill the remaining holes below each column's first valid pixel with a 9x9 dilation.
  cv::Mat top = top_mask(s4), dil;
  cv::dilate(s4, dil, full9);
  cv::Mat s5 = s4.clone();
  assign_where(s5, dil, ~where_above(s4, 0.01f) & top);

  top = top_mask(s5);
  cv::Mat s7 = s5.clone();
  for (int it = 0; it < 6; ++it) {
    cv::Mat empty(h, w, CV_8U);
    for (int i = 0; i < h * w; ++i) empty.at<uint8_t>(i) = s7.at<float>(i) < 0.01f && top.at<uint8_t>(i) ? 255 : 0;
    cv::dilate(s7, dil, full5);
    assign_where(s7, dil, empty);
  }
  const cv::Mat v = where_above(s7, 0.01f) & top;  // computed once, used for both blurs
  cv::medianBlur(s7, blurred, 5);
  assign_where(s7, blurred, v);
  cv::bilateralFilter(s7, blurred, 5, 0.5, 2.0);
  assign_where(s7, blurred, v);

  invert_valid(s7, max_depth);
  return std::vector<float>(s7.begin<float>(), s7.end<float>());
}

std::vector<float> fill_depth(const std::vector<uint16_t>& raw, int h, int w, const ModelConfig& config) {
  if (raw.size() != size_t(h) * size_t(w))
    throw Error("fill_depth: depth image has " + std::to_string(raw.size()) + " pixels, expected " +
                std::to_string(h) + "x" + std::to_string(w));
  const float max_depth = float(config.fill_max_depth);
  std::vector<float> m(raw.size());
  if (config.dataset == "linemod") {
    // uint16 / 1000.0 is float64 in numpy, then float32 inside ip_basic; * 1000.0 stays float32.
    for (size_t i = 0; i < raw.size(); ++i) m[i] = float(double(raw[i]) / 1000.0);
    std::vector<float> f = fill_in_multiscale(m, h, w, max_depth);
    // numpy's float32 -> uint16 cast: int32 conversion, low 16 bits (depth beyond max_depth wraps).
    for (float& x : f) x = float(uint16_t(int32_t(x * 1000.0f)));
    return f;
  }
  if (config.dataset == "ycb") {
    // cam_scale is a float32 scalar (meta factor_depth): the division is already float32.
    const float cam_scale = float(std::lround(1.0 / config.depth_to_m));
    for (size_t i = 0; i < raw.size(); ++i) m[i] = float(raw[i]) / cam_scale;
    std::vector<float> f = fill_in_multiscale(m, h, w, max_depth);
    for (float& x : f) x *= cam_scale;
    return f;
  }
  throw Error("fill_depth: unknown dataset '" + config.dataset + "' (expected linemod or ycb)");
}

}  // namespace vkpose
