// Plain C++ reference implementations (double accumulation) that the GPU kernels are tested
// against. Layouts match the engine: row-major, channels-last.
#pragma once
#include <cstdint>
#include <vector>

namespace vkpose::test {

// c[M,N] = a[M,K] * b[K,N] + bias; `abs_sum` (optional) gets sum_k |a*b| per element, the
// scale of the rounding error an fp32 kernel may make.
std::vector<double> ref_matmul(const std::vector<float>& a, const std::vector<float>& b, const std::vector<float>* bias,
                               int64_t M, int64_t N, int64_t K, std::vector<double>* abs_sum = nullptr);
// x [H,W,Cin], w [KH,KW,Cin,Cout] -> [OH,OW,Cout]; `pad` zeros top/left, `pad_end` bottom/right
std::vector<double> ref_conv2d(const std::vector<float>& x, const std::vector<float>& w, const std::vector<float>* bias,
                               int64_t H, int64_t W, int64_t Cin, int64_t KH, int64_t KW, int64_t Cout, int stride,
                               int pad, int pad_end, int64_t* OH, int64_t* OW, std::vector<double>* abs_sum = nullptr);
double ref_relu(double x);
double ref_leaky_relu(double x, double slope);
double ref_gelu(double x);  // exact: 0.5 x (1 + erf(x / sqrt 2))
std::vector<double> ref_layer_norm(const std::vector<float>& x, const std::vector<float>& g, const std::vector<float>& b,
                                   int64_t rows, int64_t C, double eps);
std::vector<double> ref_softmax(const std::vector<float>& x, int64_t rows, int64_t C);

// Swin (S)W-MSA as mmseg computes it (pad, roll by -shift, window partition, relative-position
// bias, shift mask, softmax, roll back, crop) on projected tokens qkv_tokens [h*w, 3C]; padded
// tokens get qkv_pad [3C] (the projection's bias). table [(2ws-1)^2, heads].
std::vector<double> ref_window_attention(const std::vector<double>& qkv_tokens, const std::vector<float>& qkv_pad,
                                         const std::vector<float>& table, int h, int w, int C, int heads, int ws,
                                         int shift, double mask_value);
// The same with the projection: x the LayerNormed tokens [h*w, C]; wqkv [C, 3C], bqkv [3C].
std::vector<double> ref_shift_window_msa(const std::vector<float>& x, const std::vector<float>& wqkv,
                                         const std::vector<float>& bqkv, const std::vector<float>& table, int h, int w,
                                         int C, int heads, int ws, int shift, double mask_value);
// F.interpolate(mode="bilinear", align_corners=False) of a channels-last image to oh x ow.
std::vector<double> ref_resize(const std::vector<float>& x, int h, int w, int c, int oh, int ow);
// F.adaptive_avg_pool2d to oh x ow: bins [floor(i h / oh), ceil((i + 1) h / oh)), likewise columns.
std::vector<double> ref_adaptive_avg_pool(const std::vector<float>& x, int h, int w, int c, int oh, int ow);
// mmseg's PatchMerging gather: out[i, j, 4k + 2di + dj] = x[2i + di, 2j + dj, k], zero outside.
std::vector<double> ref_patch_merge(const std::vector<float>& x, int h, int w, int c);

}  // namespace vkpose::test
