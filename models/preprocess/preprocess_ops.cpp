#include "models/preprocess/preprocess_ops.h"

#include "engine/device.h"
#include "core/error.h"
#include "engine/ops/grid.h"
#include "engine/ops/read_path.h"

namespace vkpose {
namespace {
constexpr int kLocal = 64;

struct NormalsPush {
  int32_t h, w, dist_thr, diff_thr;
  float mm_div;
};
struct ImagePush {
  int32_t h, w;
};
struct AngleImagePush {
  int32_t n;
};
struct GatherPush {
  int32_t n, pixels;
};

void expect_image(const std::string& op, const std::vector<TensorDesc>& in, size_t i, int64_t channels) {
  expect_dtype(op, in, i, DType::F32);
  const bool ok = channels == 0 ? in[i].rank() == 2 : in[i].rank() == 3 && in[i].dim(2) == channels;
  if (!ok || in[i].dim(0) < 1 || in[i].dim(1) < 1)
    shape_error(op, "input " + std::to_string(i) + " must be [H,W" + (channels ? "," + std::to_string(channels) : "") + "]",
                in);
  if (in[i].numel() >= (int64_t(1) << 31) / 4) shape_error(op, "image too large for 32-bit indexing", in);
}

void expect_camera(const std::string& op, const std::vector<TensorDesc>& in, size_t i) {
  expect_dtype(op, in, i, DType::F32);
  if (in[i].shape != Shape{4}) shape_error(op, "camera must be f32[4] (fx, fy, cx, cy)", in);
}

void expect_same_hw(const std::string& op, const std::vector<TensorDesc>& in, size_t a, size_t b) {
  if (in[a].dim(0) != in[b].dim(0) || in[a].dim(1) != in[b].dim(1))
    shape_error(op, "inputs " + std::to_string(a) + " and " + std::to_string(b) + " differ in H, W", in);
}
}  // namespace

std::vector<TensorDesc> DepthNormals::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_image(kind(), in, 0, 0);
  expect_camera(kind(), in, 1);
  // 8·R²·DIFF·2 (the |ddx| bound) and det·d = (6R²)²·DIST must fit in int32.
  if (p_.kernel < 1 || p_.kernel > 8 || p_.dist_thr_mm < 1 || p_.dist_thr_mm > 65536 || p_.diff_thr_mm < 1 ||
      p_.diff_thr_mm > 1024 || !(p_.raw_per_mm > 0.f))
    shape_error(kind(), "normal parameters out of range (kernel 1..8, dist_thr 1..65536 mm, diff_thr 1..1024 mm, "
                        "raw_per_mm > 0)", in);
  return {{DType::F32, {in[0].dim(0), in[0].dim(1), 4}}};
}

void DepthNormals::record(RecordContext& ctx) const {
  const int64_t h = ctx.in_desc[0].dim(0), w = ctx.in_desc[0].dim(1);
  const ReadOperand depth = float_operand(ctx.in[0], DType::F32, 1);
  const ReadPath path = choose_read_path(ctx.context.caps(), {depth});
  const BindingType S = BindingType::Storage;
  const Pipeline& pipe = ctx.pipeline({kernel_variant("preprocess_depth_normals", path), {read_binding_type(path), S, S},
                                       sizeof(NormalsPush), {kLocal, p_.kernel}});
  ctx.dispatch(pipe, {read_binding(path, depth), {ctx.in[1]}, {ctx.out[0], Access::Write}},
               NormalsPush{int32_t(h), int32_t(w), p_.dist_thr_mm, p_.diff_thr_mm, p_.raw_per_mm},
               grid_1d(ctx.context.caps(), h * w, kLocal), 60.0 * double(h * w));
}

std::vector<TensorDesc> NormalAngles::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 1);
  expect_image(kind(), in, 0, 4);
  const TensorDesc img{DType::F32, {in[0].dim(0), in[0].dim(1), 3}};
  return {img, img, {DType::U32, {6}}};
}

void NormalAngles::record(RecordContext& ctx) const {
  const int64_t h = ctx.in_desc[0].dim(0), w = ctx.in_desc[0].dim(1);
  const DeviceCaps& caps = ctx.context.caps();
  const ReadOperand raw = float_operand(ctx.in[0], DType::F32, 4);
  const ReadPath path = choose_read_path(caps, {raw});
  // The min-max reduces per subgroup where the device has subgroup arithmetic, else per
  // workgroup in shared memory.
  const bool subgroups = has_subgroup_arithmetic(caps);
  const BindingType S = BindingType::Storage;
  const Pipeline& pipe = ctx.pipeline({kernel_variant("preprocess_normal_angles", path, subgroups),
                                       {read_binding_type(path), S, S, S}, sizeof(ImagePush), {kLocal}});
  ctx.fill_zero(ctx.out[2], ctx.label + " range");
  ctx.dispatch(pipe,
               {read_binding(path, raw), {ctx.out[0], Access::Write}, {ctx.out[1], Access::Write},
                {ctx.out[2], Access::ReadWrite}},
               ImagePush{int32_t(h), int32_t(w)}, grid_1d(caps, h * w, kLocal), 200.0 * double(h * w));
}

std::vector<TensorDesc> AngleImage::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 2);
  expect_image(kind(), in, 0, 3);
  expect_dtype(kind(), in, 1, DType::U32);
  if (in[1].shape != Shape{6}) shape_error(kind(), "range must be u32[6]", in);
  return {in[0], {DType::F32, {6}}};
}

void AngleImage::record(RecordContext& ctx) const {
  const int64_t n = ctx.in_desc[0].numel();
  const std::vector<BindingType> types(4, BindingType::Storage);
  const std::vector<Binding> b = {{ctx.in[0]}, {ctx.in[1]}, {ctx.out[1], Access::ReadWrite}, {ctx.out[0], Access::Write}};
  ctx.dispatch(ctx.pipeline({"preprocess_angle_image", types, sizeof(AngleImagePush), {kLocal, 0}}), b,
               AngleImagePush{int32_t(n)}, {1, 1, 1}, 30.0);
  ctx.dispatch(ctx.pipeline({"preprocess_angle_image", types, sizeof(AngleImagePush), {kLocal, 1}}), b,
               AngleImagePush{int32_t(n)}, grid_1d(ctx.context.caps(), n, kLocal), 3.0 * double(n));
}

std::vector<TensorDesc> GatherPoints::infer(const std::vector<TensorDesc>& in) const {
  expect_inputs(kind(), in, 4);
  expect_dtype(kind(), in, 0, DType::F32);
  expect_image(kind(), in, 1, 3);
  expect_image(kind(), in, 2, 3);
  expect_same_hw(kind(), in, 1, 2);
  expect_dtype(kind(), in, 3, DType::I32);
  if (in[3].rank() != 1 || in[3].dim(0) < 1) shape_error(kind(), "choose must be i32[N]", in);
  const int64_t n = in[3].dim(0);
  if (in[0].shape != Shape{n, 3}) shape_error(kind(), "xyz must be f32[N,3] for the N chosen pixels", in);
  return {{DType::F32, {n, 9}}, {DType::F32, {n, 3}}, {DType::F32, {n, 4}}};
}

void GatherPoints::record(RecordContext& ctx) const {
  const int64_t n = ctx.in_desc[3].dim(0), pixels = ctx.in_desc[1].dim(0) * ctx.in_desc[1].dim(1);
  const Pipeline& pipe =
      ctx.pipeline({"preprocess_gather_points", std::vector<BindingType>(7, BindingType::Storage), sizeof(GatherPush), {kLocal}});
  ctx.dispatch(pipe,
               {{ctx.in[0]}, {ctx.in[1]}, {ctx.in[2]}, {ctx.in[3]}, {ctx.out[0], Access::Write}, {ctx.out[1], Access::Write},
                {ctx.out[2], Access::Write}},
               GatherPush{int32_t(n), int32_t(pixels)}, grid_1d(ctx.context.caps(), n, kLocal), 0.0);
}

}  // namespace vkpose
