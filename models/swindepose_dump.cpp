#include "models/swindepose_dump.h"

namespace vkpose {
namespace {

// [rows, C] -> [C, rows]
std::vector<float> channels_first(const std::vector<float>& v, int64_t c) {
  const int64_t rows = int64_t(v.size()) / c;
  std::vector<float> out(v.size());
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t k = 0; k < c; ++k) out[size_t(k * rows + r)] = v[size_t(r * c + k)];
  return out;
}

}  // namespace

std::vector<DumpEntry> add_dump_outputs(Graph& g, const SwinDePoseGraph& net, const ModelConfig& c) {
  std::vector<DumpEntry> table;
  auto out = [&](const std::string& golden, Tensor t, DumpLayout layout, Shape shape) {
    g.output(golden, t);
    table.push_back({golden, t, layout, std::move(shape)});
  };
  using L = DumpLayout;
  const int64_t H = c.img_h, W = c.img_w, N = c.n_points;
  out("pre.normals", net.pre.normals, L::Same, {H, W, 3});
  out("pre.angles_deg", net.pre.angles_deg, L::Same, {H, W, 3});
  out("pre.nrm_angles", net.pre.image, L::AngleCodes, {1, 3, H, W});
  out("pre.cld_angle_nrm", net.pre.cld, L::ChannelsFirst, {1, 9, N});
  for (size_t i = 0; i < net.pre.levels.size(); ++i) {
    const PointLevel& l = net.pre.levels[i];
    const std::string s = std::to_string(i);
    auto rows = [&](Tensor t) { Shape sh = g.desc(t).shape; sh.insert(sh.begin(), 1); return sh; };
    out("pre.cld_xyz" + s, l.xyz, L::Same, rows(l.xyz));
    out("pre.cld_nei_idx" + s, l.nei, L::Same, rows(l.nei));
    out("pre.cld_sub_idx" + s, l.sub, L::Same, rows(l.sub));
    out("pre.cld_interp_idx" + s, l.interp, L::Same, rows(l.interp));
  }
  auto chw = [&](Tensor t) {  // [h, w, C] -> [1, C, h, w]
    const Shape& s = g.desc(t).shape;
    return Shape{1, s[2], s[0], s[1]};
  };
  out("net.swin.patch_embed", net.image.swin.patch_embed, L::ChannelsFirst, chw(net.image.swin.patch_embed));
  for (size_t i = 0; i < net.image.swin.stages.size(); ++i)
    out("net.swin.out" + std::to_string(i), net.image.swin.stages[i], L::ChannelsFirst, chw(net.image.swin.stages[i]));
  out("net.uper.psp_out", net.image.uper.psp, L::ChannelsFirst, chw(net.image.uper.psp));
  out("net.uper.out", net.image.uper.out, L::ChannelsFirst, chw(net.image.uper.out));
  auto cn = [&](Tensor t, bool trailing_one) {  // [n, C] -> [1, C, n(, 1)]
    const Shape& s = g.desc(t).shape;
    return trailing_one ? Shape{1, s[1], s[0], 1} : Shape{1, s[1], s[0]};
  };
  out("net.img.nrm_emb_c", net.image.point_features, L::ChannelsFirst, cn(net.image.point_features, false));
  out("net.rndla.fc0", net.points.fc0, L::ChannelsFirst, cn(net.points.fc0, true));
  for (size_t i = 0; i < net.points.enc.size(); ++i) {
    out("net.rndla.enc" + std::to_string(i), net.points.enc[i], L::ChannelsFirst, cn(net.points.enc[i], true));
    out("net.rndla.pool" + std::to_string(i), net.points.pool[i], L::ChannelsFirst, cn(net.points.pool[i], true));
  }
  for (size_t j = 0; j < net.points.dec.size(); ++j)
    out("net.rndla.dec" + std::to_string(j), net.points.dec[j], L::ChannelsFirst,
        cn(net.points.dec[j], j + 1 < net.points.dec.size()));
  out("net.fuse.rgbd_emb", net.fused, L::ChannelsFirst, cn(net.fused, false));
  out("net.head.pred_rgbd_segs", net.heads.seg, L::ChannelsFirst, cn(net.heads.seg, false));
  out("net.head.pred_ctr_ofs", net.heads.ctr, L::Same, {1, 1, N, 3});
  out("net.head.pred_kp_ofs", net.heads.kp, L::Keypoints, {1, c.n_kps, N, 3});
  return table;
}

std::vector<TensorBlob> read_dump(const Program& program, const std::vector<DumpEntry>& table) {
  std::vector<TensorBlob> out;
  for (const DumpEntry& e : table) {
    const TensorDesc& d = program.output_desc(e.tensor);
    if (d.dtype == DType::I32) {
      std::vector<int32_t> v(size_t(d.numel()));
      program.read_output(e.tensor, v.data(), v.size() * 4);
      out.push_back(TensorBlob::i32(e.golden, e.golden_shape, v));
      continue;
    }
    std::vector<float> v = program.output_f32(e.tensor);
    switch (e.layout) {
      case DumpLayout::Same: break;
      case DumpLayout::ChannelsFirst: v = channels_first(v, d.dim(-1)); break;
      case DumpLayout::AngleCodes: {
        std::vector<float> cf = channels_first(v, 3);
        std::vector<uint8_t> codes(cf.size());
        for (size_t i = 0; i < cf.size(); ++i) codes[i] = uint8_t(cf[i]);
        out.push_back(TensorBlob::u8(e.golden, e.golden_shape, codes));
        continue;
      }
      case DumpLayout::Keypoints: {
        const int64_t n = d.dim(0), kps = d.dim(1) / 3;
        std::vector<float> t(v.size());
        for (int64_t i = 0; i < n; ++i)
          for (int64_t k = 0; k < kps; ++k)
            for (int x = 0; x < 3; ++x) t[size_t((k * n + i) * 3 + x)] = v[size_t(i * kps * 3 + k * 3 + x)];
        v = std::move(t);
        break;
      }
    }
    out.push_back(TensorBlob::f32(e.golden, e.golden_shape, v));
  }
  return out;
}

}  // namespace vkpose
