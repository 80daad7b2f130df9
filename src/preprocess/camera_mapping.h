// Any camera to the model's input: a depth image of another size is resized (nearest neighbour)
// to the smallest size that covers the model's W x H with the aspect ratio kept (to the nearest
// pixel), then centre-cropped to W x H; the intrinsics follow. Nearest neighbour, because depth must not
// be interpolated across object edges (a blend of a foreground and a background depth is a point
// in mid-air) nor with the holes (0 = no measurement). A crop or resize changes only the
// intrinsics, so the poses the model finds are in the original camera's frame as they are.
//
// Precisely, for an input w x h and a model W x H (integer arithmetic throughout):
//   if W*h >= H*w: rw = W, rh = max(H, round(h*W/w)), else: rh = H, rw = max(W, round(w*H/h))
//   (round half up: (2*h*W + w) / (2*w)); x0 = (rw - W) / 2, y0 = (rh - H) / 2 (floor)
//   model pixel (u, v) <- input pixel ((2*(u+x0)+1)*w / (2*rw), (2*(v+y0)+1)*h / (2*rh)) (floor):
//   the input pixel under the centre of the resized pixel
//   fx' = fx*rw/w, cx' = (cx+0.5)*rw/w - 0.5 - x0, and the same for fy, cy with rh/h, y0.
// An upscale by more than `max_upscale` (rw > max_upscale * w) is refused, naming the sizes.
// MappingMode::Crop keeps the pixel scale instead (for a model trained on a window of a camera,
// like the bundled example): rw = w, rh = h, the window's corner (x0, y0) given or centred, and
// the same formulas (then src = u + x0, fx' = fx); an image smaller than the window is refused.
// weights_converter/reference/camera_mapping.py is the same mapping in numpy.
#pragma once
#include <cstdint>
#include <vector>

#include "src/io/camera.h"
#include "src/io/depth_image.h"

namespace vkpose {

struct CameraMapping {
  int in_width = 0, in_height = 0;        // the camera's image
  int out_width = 0, out_height = 0;      // the model's input
  int resized_width = 0, resized_height = 0;
  int x0 = 0, y0 = 0;                      // the crop's corner in the resized image
  std::vector<int32_t> src_col, src_row;   // model column / row -> input column / row
  bool identity() const { return in_width == out_width && in_height == out_height; }
};

inline constexpr double kMaxUpscale = 2.0;

enum class MappingMode { Resize, Crop };
struct MappingOptions {
  MappingMode mode = MappingMode::Resize;
  int crop_x = -1, crop_y = -1;  // Crop: the window's top-left input pixel; -1: centred
  double max_upscale = kMaxUpscale;
};

// Throws an Error naming the sizes when the image cannot be mapped (an upscale beyond
// max_upscale; a crop window outside the image).
CameraMapping plan_camera_mapping(int in_width, int in_height, int out_width, int out_height,
                                  const MappingOptions& options = {});
// The whole image resized (nearest neighbour, the same formulas with x0 = y0 = 0) to rw x rh:
// how a frame is brought to the focal length a window model was trained at.
CameraMapping plan_rescale(int in_width, int in_height, int rw, int rh);
// `out` is resized to the model's input; values are copied, never interpolated. A colour image
// (packed R, G, B of the depth's size) takes the same source pixels, so the two stay aligned.
void map_depth(const CameraMapping& m, const uint16_t* in, std::vector<uint16_t>& out);
void map_color(const CameraMapping& m, const uint8_t* rgb, std::vector<uint8_t>& out);
CameraIntrinsics map_intrinsics(const CameraMapping& m, const CameraIntrinsics& k);

}  // namespace vkpose
