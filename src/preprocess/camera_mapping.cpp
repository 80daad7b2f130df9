#include "src/preprocess/camera_mapping.h"

#include <sstream>

#include "core/error.h"

namespace vkpose {
namespace {

// Model pixel -> the input pixel under the centre of its resized pixel (the header's formula).
void fill_sources(CameraMapping& m) {
  m.src_col.resize(size_t(m.out_width)), m.src_row.resize(size_t(m.out_height));
  for (int u = 0; u < m.out_width; ++u)
    m.src_col[size_t(u)] = int32_t((2 * int64_t(u + m.x0) + 1) * m.in_width / (2 * int64_t(m.resized_width)));
  for (int v = 0; v < m.out_height; ++v)
    m.src_row[size_t(v)] = int32_t((2 * int64_t(v + m.y0) + 1) * m.in_height / (2 * int64_t(m.resized_height)));
}

}  // namespace

CameraMapping plan_camera_mapping(int w, int h, int W, int H, const MappingOptions& o) {
  if (w <= 0 || h <= 0) throw Error("the depth image is " + std::to_string(w) + "x" + std::to_string(h) + ": empty");
  CameraMapping m;
  m.in_width = w, m.in_height = h, m.out_width = W, m.out_height = H;
  const int64_t lw = w, lh = h;
  std::ostringstream s;
  s << "the depth image is " << w << "x" << h << ", the model takes " << W << "x" << H << ": ";
  if (o.mode == MappingMode::Crop) {
    m.resized_width = w, m.resized_height = h;
    m.x0 = o.crop_x < 0 ? (w - W) / 2 : o.crop_x;
    m.y0 = o.crop_y < 0 ? (h - H) / 2 : o.crop_y;
    if (w < W || h < H || m.x0 < 0 || m.y0 < 0 || m.x0 + W > w || m.y0 + H > h) {
      s << "the " << W << "x" << H << " crop window at (" << m.x0 << ", " << m.y0 << ") does not fit in the image";
      throw Error(s.str());
    }
  } else {
    if (int64_t(W) * lh >= int64_t(H) * lw) {
      m.resized_width = W;
      m.resized_height = int(std::max<int64_t>(H, (2 * lh * W + lw) / (2 * lw)));
    } else {
      m.resized_height = H;
      m.resized_width = int(std::max<int64_t>(W, (2 * lw * H + lh) / (2 * lh)));
    }
    if (m.resized_width > o.max_upscale * w || m.resized_height > o.max_upscale * h) {
      s << "covering it needs an upscale by " << double(m.resized_width) / w << ", at most " << o.max_upscale
        << " is allowed";
      throw Error(s.str());
    }
    m.x0 = (m.resized_width - W) / 2, m.y0 = (m.resized_height - H) / 2;
  }
  fill_sources(m);
  return m;
}

CameraMapping plan_rescale(int w, int h, int rw, int rh) {
  if (w <= 0 || h <= 0 || rw <= 0 || rh <= 0)
    throw Error("rescaling a " + std::to_string(w) + "x" + std::to_string(h) + " image to " + std::to_string(rw) + "x" +
                std::to_string(rh) + ": empty");
  CameraMapping m;
  m.in_width = w, m.in_height = h, m.out_width = rw, m.out_height = rh, m.resized_width = rw, m.resized_height = rh;
  fill_sources(m);
  return m;
}

namespace {

template <class T, int Channels>
void map_pixels(const CameraMapping& m, const T* in, std::vector<T>& out) {
  out.resize(size_t(m.out_width) * m.out_height * Channels);
  for (int v = 0; v < m.out_height; ++v) {
    const T* row = in + size_t(m.src_row[size_t(v)]) * m.in_width * Channels;
    T* dst = &out[size_t(v) * m.out_width * Channels];
    for (int u = 0; u < m.out_width; ++u)
      for (int ch = 0; ch < Channels; ++ch) dst[u * Channels + ch] = row[size_t(m.src_col[size_t(u)]) * Channels + ch];
  }
}

}  // namespace

void map_depth(const CameraMapping& m, const uint16_t* in, std::vector<uint16_t>& out) { map_pixels<uint16_t, 1>(m, in, out); }
void map_color(const CameraMapping& m, const uint8_t* rgb, std::vector<uint8_t>& out) { map_pixels<uint8_t, 3>(m, rgb, out); }

CameraIntrinsics map_intrinsics(const CameraMapping& m, const CameraIntrinsics& k) {
  const double sx = double(m.resized_width) / m.in_width, sy = double(m.resized_height) / m.in_height;
  CameraIntrinsics out;
  out.fx = k.fx * sx, out.fy = k.fy * sy;
  out.cx = (k.cx + 0.5) * sx - 0.5 - m.x0;
  out.cy = (k.cy + 0.5) * sy - 0.5 - m.y0;
  out.width = m.out_width, out.height = m.out_height;
  return out;
}

}  // namespace vkpose
