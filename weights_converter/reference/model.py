"""Plain-PyTorch SwinDePose reference (inference semantics of the official code).

Module names reproduce the official state_dict keys exactly (mmseg 0.29.1 /
mmcv 1.7 naming, registration order = state_dict order).  The forward pass
follows the official swin_de_pose/models/SwinDePose.py (mmseg's swin.py and uper_head.py, RandLA/RandLANet.py) including its oddities (weights_converter/README.md, "The official code: findings"): zero padding
after LayerNorm with unmasked pad tokens, the -100 shift mask, mmseg's Unfold
PatchMerging order, UPerHead without BatchNorm, RandLA BN eps 1e-6 +
LeakyReLU(0.2) vs head BN eps 1e-5 + ReLU, no decoder_0, bilinear with
align_corners=False, upsample-to-full-resolution-then-gather.

`SwinDePose.forward(inputs)` returns a dict of named intermediates (the names
used in golden.safetensors, see README.md).
"""

import torch
import torch.nn as nn
import torch.nn.functional as F

from . import config as C


# --------------------------------------------------------------------------- Swin

def rel_position_index(ws):
    """mmseg's construction (double-step sequence + flip)."""
    seq1 = torch.arange(0, (2 * ws - 1) * ws, 2 * ws - 1)
    seq2 = torch.arange(0, ws, 1)
    coords = (seq1[:, None] + seq2[None, :]).reshape(1, -1)
    idx = coords + coords.T
    return idx.flip(1).contiguous()


def rel_position_index_closed_form(ws):
    """index[a,b] = (ra-rb+ws-1)*(2ws-1) + (ca-cb+ws-1) (mmseg swin.py WindowMSA.double_step_seq)."""
    r = torch.arange(ws).repeat_interleave(ws)
    c = torch.arange(ws).repeat(ws)
    return (r[:, None] - r[None, :] + ws - 1) * (2 * ws - 1) + (c[:, None] - c[None, :] + ws - 1)


def shift_attn_mask(hp, wp, ws, shift, value=-100.0, device=None):
    """[nW, ws*ws, ws*ws] mask on the padded, shifted grid (mmseg swin.py ShiftWindowMSA.forward), built on `device`."""
    def lab(n):
        i = torch.arange(n, device=device)
        return torch.where(i < n - ws, 0, torch.where(i < n - shift, 1, 2))
    region = (3 * lab(hp)[:, None] + lab(wp)[None, :]).float()  # [hp, wp]
    win = region.view(hp // ws, ws, wp // ws, ws).permute(0, 2, 1, 3).reshape(-1, ws * ws)
    diff = win[:, None, :] - win[:, :, None]
    return torch.where(diff != 0, torch.full_like(diff, value), torch.zeros_like(diff))


class WindowMSA(nn.Module):
    def __init__(self, dim, heads, ws, qkv_bias=True):
        super().__init__()
        self.dim, self.heads, self.ws = dim, heads, ws
        self.scale = (dim // heads) ** -0.5
        self.relative_position_bias_table = nn.Parameter(torch.zeros((2 * ws - 1) ** 2, heads))
        self.register_buffer("relative_position_index", rel_position_index(ws))
        self.qkv = nn.Linear(dim, 3 * dim, bias=qkv_bias)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x, mask=None):
        Bw, n, c = x.shape
        h = self.heads
        qkv = self.qkv(x).reshape(Bw, n, 3, h, c // h).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        q = q * self.scale
        attn = q @ k.transpose(-2, -1)                                   # [Bw, h, n, n]
        bias = self.relative_position_bias_table[self.relative_position_index.view(-1)]
        attn = attn + bias.view(n, n, h).permute(2, 0, 1).unsqueeze(0)
        if mask is not None:
            nw = mask.shape[0]
            attn = attn.view(Bw // nw, nw, h, n, n) + mask.unsqueeze(1).unsqueeze(0)
            attn = attn.view(-1, h, n, n)
        attn = attn.softmax(dim=-1)
        x = (attn @ v).transpose(1, 2).reshape(Bw, n, c)
        return self.proj(x)


class ShiftWindowMSA(nn.Module):
    def __init__(self, dim, heads, ws, shift, qkv_bias, mask_value):
        super().__init__()
        self.ws, self.shift, self.mask_value = ws, shift, mask_value
        self.w_msa = WindowMSA(dim, heads, ws, qkv_bias)

    def forward(self, x, hw):
        B, L, Cc = x.shape
        H, W = hw
        ws = self.ws
        x = x.view(B, H, W, Cc)
        pad_r = (ws - W % ws) % ws
        pad_b = (ws - H % ws) % ws
        x = F.pad(x, (0, 0, 0, pad_r, 0, pad_b))          # zeros AFTER the LayerNorm, not masked
        Hp, Wp = x.shape[1], x.shape[2]
        if self.shift > 0:
            x = torch.roll(x, shifts=(-self.shift, -self.shift), dims=(1, 2))
            mask = shift_attn_mask(Hp, Wp, ws, self.shift, self.mask_value, x.device).to(x.dtype)
        else:
            mask = None
        win = x.view(B, Hp // ws, ws, Wp // ws, ws, Cc).permute(0, 1, 3, 2, 4, 5).reshape(-1, ws * ws, Cc)
        win = self.w_msa(win, mask)
        x = win.view(B, Hp // ws, Wp // ws, ws, ws, Cc).permute(0, 1, 3, 2, 4, 5).reshape(B, Hp, Wp, Cc)
        if self.shift > 0:
            x = torch.roll(x, shifts=(self.shift, self.shift), dims=(1, 2))
        x = x[:, :H, :W, :].contiguous()
        return x.view(B, H * W, Cc)


class FFN(nn.Module):
    def __init__(self, dim, hidden):
        super().__init__()
        self.layers = nn.Sequential(
            nn.Sequential(nn.Linear(dim, hidden), nn.GELU(), nn.Dropout(0.0)),
            nn.Linear(hidden, dim), nn.Dropout(0.0))

    def forward(self, x, identity):
        return identity + self.layers(x)


class SwinBlock(nn.Module):
    def __init__(self, dim, heads, hidden, ws, shift, cfg):
        super().__init__()
        eps = cfg["ln_eps"]
        self.norm1 = nn.LayerNorm(dim, eps=eps)
        self.attn = ShiftWindowMSA(dim, heads, ws, ws // 2 if shift else 0, cfg["qkv_bias"], cfg["shift_mask_value"])
        self.norm2 = nn.LayerNorm(dim, eps=eps)
        self.ffn = FFN(dim, hidden)

    def forward(self, x, hw):
        x = x + self.attn(self.norm1(x), hw)
        return self.ffn(self.norm2(x), identity=x)


class PatchMerging(nn.Module):
    """mmseg Unfold variant: channel index c*4 + (di*2+dj); corner pad to even."""
    def __init__(self, cin, cout, eps):
        super().__init__()
        self.norm = nn.LayerNorm(4 * cin, eps=eps)
        self.reduction = nn.Linear(4 * cin, cout, bias=False)

    def forward(self, x, hw):
        B, L, Cc = x.shape
        H, W = hw
        x = x.view(B, H, W, Cc).permute(0, 3, 1, 2)
        x = F.pad(x, (0, W % 2, 0, H % 2))
        H2, W2 = x.shape[2] // 2, x.shape[3] // 2
        x = F.unfold(x, kernel_size=2, stride=2).transpose(1, 2)  # [B, H2*W2, 4C]
        return self.reduction(self.norm(x)), (H2, W2)


class PatchEmbed(nn.Module):
    def __init__(self, cin, dim, p, eps):
        super().__init__()
        self.p = p
        self.projection = nn.Conv2d(cin, dim, kernel_size=p, stride=p)
        self.norm = nn.LayerNorm(dim, eps=eps)

    def forward(self, x):
        H, W = x.shape[2:]
        x = F.pad(x, (0, (-W) % self.p, 0, (-H) % self.p))     # 'corner' adaptive padding
        x = self.projection(x)
        hw = (x.shape[2], x.shape[3])
        return self.norm(x.flatten(2).transpose(1, 2)), hw


class SwinStage(nn.Module):
    def __init__(self, dim, depth, heads, cfg, downsample):
        super().__init__()
        self.blocks = nn.ModuleList([
            SwinBlock(dim, heads, int(cfg["mlp_ratio"] * dim), cfg["window_size"], i % 2 == 1, cfg)
            for i in range(depth)])
        if downsample:
            self.downsample = PatchMerging(dim, 2 * dim, cfg["ln_eps"])
        else:
            self.downsample = None


class SwinTransformer(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        dims = C.stage_dims(cfg)
        n = len(dims)
        self.patch_embed = PatchEmbed(cfg["in_chans"], dims[0], cfg["patch_size"], cfg["ln_eps"])
        self.stages = nn.ModuleList([
            SwinStage(dims[i], cfg["depths"][i], cfg["num_heads"][i], cfg, i < n - 1) for i in range(n)])
        for i in range(n):
            self.add_module("norm%d" % i, nn.LayerNorm(dims[i], eps=cfg["ln_eps"]))
        self.dims = dims

    def forward(self, x, dump=None):
        x, hw = self.patch_embed(x)
        if dump is not None:
            dump["swin.patch_embed"] = x.transpose(1, 2).reshape(x.shape[0], -1, *hw)
        outs = []
        for i, st in enumerate(self.stages):
            for blk in st.blocks:
                x = blk(x, hw)
            o = getattr(self, "norm%d" % i)(x)
            outs.append(o.view(-1, hw[0], hw[1], self.dims[i]).permute(0, 3, 1, 2).contiguous())
            if st.downsample is not None:
                x, hw = st.downsample(x, hw)
        return outs


# --------------------------------------------------------------------------- UPerHead

class ConvModule(nn.Module):
    """mmcv ConvModule with norm_cfg=None: conv (with bias) + ReLU."""
    def __init__(self, cin, cout, k):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, padding=k // 2, bias=True)

    def forward(self, x):
        return F.relu(self.conv(x))


def resize(x, size):
    return F.interpolate(x, size=tuple(size), mode="bilinear", align_corners=False)


class UPerHead(nn.Module):
    def __init__(self, in_channels, ch, pool_scales, num_classes):
        super().__init__()
        self.conv_seg = nn.Conv2d(ch, num_classes, kernel_size=1)    # unused at inference
        self.psp_modules = nn.ModuleList([
            nn.Sequential(nn.AdaptiveAvgPool2d(s), ConvModule(in_channels[-1], ch, 1)) for s in pool_scales])
        self.bottleneck = ConvModule(in_channels[-1] + len(pool_scales) * ch, ch, 3)
        self.lateral_convs = nn.ModuleList([ConvModule(c, ch, 1) for c in in_channels[:-1]])
        self.fpn_convs = nn.ModuleList([ConvModule(ch, ch, 3) for _ in in_channels[:-1]])
        self.fpn_bottleneck = ConvModule(len(in_channels) * ch, ch, 3)

    def forward(self, inputs, dump=None):
        x = inputs[-1]
        ppm = [resize(m(x), x.shape[2:]) for m in self.psp_modules]
        lat = [l(inputs[i]) for i, l in enumerate(self.lateral_convs)]
        psp = self.bottleneck(torch.cat([x] + ppm, dim=1))
        lat.append(psp)
        if dump is not None:
            dump["uper.psp_out"] = psp
        for i in range(len(lat) - 1, 0, -1):
            lat[i - 1] = lat[i - 1] + resize(lat[i], lat[i - 1].shape[2:])
        outs = [self.fpn_convs[i](lat[i]) for i in range(len(lat) - 1)] + [lat[-1]]
        for i in range(len(outs) - 1, 0, -1):
            outs[i] = resize(outs[i], outs[0].shape[2:])
        return self.fpn_bottleneck(torch.cat(outs, dim=1))       # Dropout2d = identity at eval


# --------------------------------------------------------------------------- RandLA / heads

class _BN(nn.Module):
    def __init__(self, c, dim, eps):
        super().__init__()
        self.bn = (nn.BatchNorm1d if dim == 1 else nn.BatchNorm2d)(c, eps=eps)

    def forward(self, x):
        return self.bn(x)


class RConv(nn.Module):
    """pytorch_utils Conv1d/Conv2d: 1x1 conv (bias only without BN) -> BN -> act."""
    def __init__(self, cin, cout, dim, bn, act, eps, bn_name="bn", slope=0.2):
        super().__init__()
        conv = nn.Conv1d(cin, cout, 1, bias=not bn) if dim == 1 else nn.Conv2d(cin, cout, 1, bias=not bn)
        self.conv = conv
        self.bn_name = bn_name if bn else None
        if bn:
            self.add_module(bn_name, _BN(cout, dim, eps))
        self.act, self.slope = act, slope

    def forward(self, x):
        x = self.conv(x)
        if self.bn_name:
            x = getattr(self, self.bn_name)(x)
        if self.act == "lrelu":
            x = F.leaky_relu(x, self.slope)
        elif self.act == "relu":
            x = F.relu(x)
        return x


def gather_neighbour(pc, idx):
    """pc [B,N,d], idx [B,M,k] -> [B,M,k,d]."""
    B, M, k = idx.shape
    d = pc.shape[2]
    f = torch.gather(pc, 1, idx.reshape(B, -1).unsqueeze(-1).expand(-1, -1, d))
    return f.reshape(B, M, k, d)


class AttPooling(nn.Module):
    def __init__(self, din, dout, eps, slope):
        super().__init__()
        self.fc = nn.Conv2d(din, din, 1, bias=False)
        self.mlp = RConv(din, dout, 2, True, "lrelu", eps, slope=slope)

    def forward(self, x):
        s = F.softmax(self.fc(x), dim=3)
        return self.mlp(torch.sum(x * s, dim=3, keepdim=True))


class BuildingBlock(nn.Module):
    def __init__(self, d, eps, slope):
        super().__init__()
        self.mlp1 = RConv(10, d // 2, 2, True, "lrelu", eps, slope=slope)
        self.att_pooling_1 = AttPooling(d, d // 2, eps, slope)
        self.mlp2 = RConv(d // 2, d // 2, 2, True, "lrelu", eps, slope=slope)
        self.att_pooling_2 = AttPooling(d, d, eps, slope)

    def forward(self, xyz, f, nei):
        nxyz = gather_neighbour(xyz, nei)                              # [B,N,k,3]
        tile = xyz.unsqueeze(2).expand(-1, -1, nei.shape[-1], -1)
        rel = tile - nxyz
        dis = torch.sqrt(torch.sum(rel ** 2, dim=-1, keepdim=True))
        enc = torch.cat([dis, rel, tile, nxyz], dim=-1).permute(0, 3, 1, 2).contiguous()  # [B,10,N,k]
        g = self.mlp1(enc)
        fn = gather_neighbour(f.squeeze(-1).permute(0, 2, 1).contiguous(), nei).permute(0, 3, 1, 2)
        a1 = self.att_pooling_1(torch.cat([fn, g], dim=1))
        g2 = self.mlp2(g)
        fn2 = gather_neighbour(a1.squeeze(-1).permute(0, 2, 1).contiguous(), nei).permute(0, 3, 1, 2)
        return self.att_pooling_2(torch.cat([fn2, g2], dim=1))


class DilatedResBlock(nn.Module):
    def __init__(self, din, d, eps, slope):
        super().__init__()
        self.slope = slope
        self.mlp1 = RConv(din, d // 2, 2, True, "lrelu", eps, slope=slope)
        self.lfa = BuildingBlock(d, eps, slope)
        self.mlp2 = RConv(d, 2 * d, 2, True, None, eps)
        self.shortcut = RConv(din, 2 * d, 2, True, None, eps)

    def forward(self, f, xyz, nei):
        x = self.mlp2(self.lfa(xyz, self.mlp1(f), nei))
        return F.leaky_relu(x + self.shortcut(f), self.slope)


def random_sample(feature, pool_idx):
    """max over the k neighbour rows: feature [B,d,N,1], pool_idx [B,M,k] -> [B,d,M,1]."""
    feature = feature.squeeze(3)
    B, M, k = pool_idx.shape
    d = feature.shape[1]
    f = torch.gather(feature, 2, pool_idx.reshape(B, 1, -1).expand(-1, d, -1))
    return f.reshape(B, d, M, k).max(dim=3, keepdim=True)[0]


def nearest_interpolation(feature, interp_idx):
    feature = feature.squeeze(3)
    B, M = interp_idx.shape[:2]
    d = feature.shape[1]
    f = torch.gather(feature, 2, interp_idx.reshape(B, 1, M).expand(-1, d, -1))
    return f.unsqueeze(3)


def make_head(cin, hidden, cout, eps):
    return nn.Sequential(
        RConv(cin, hidden, 1, True, "relu", eps, bn_name="normlayer"),
        RConv(hidden, hidden, 1, True, "relu", eps, bn_name="normlayer"),
        RConv(hidden, hidden, 1, True, "relu", eps, bn_name="normlayer"),
        RConv(hidden, cout, 1, False, None, eps))


class SwinDePose(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        if isinstance(cfg, str):
            cfg = C.get_config(cfg)
        self.cfg = cfg
        dims = C.stage_dims(cfg)
        ch = cfg["uper_channels"]
        eps_r, slope = cfg["randla_bn_eps"], cfg["randla_leaky_slope"]
        self.swin_ffb = SwinTransformer(cfg)
        self.psp_head = UPerHead(dims, ch, cfg["uper_pool_scales"], cfg["uper_num_classes"])
        self.rndla_pre_stages = RConv(cfg["randla_in_c"], cfg["randla_fc0_out"], 1, True, "lrelu", eps_r, slope=slope)
        blocks = []
        din = cfg["randla_fc0_out"]
        for d in cfg["randla_d_out"]:
            blocks.append(DilatedResBlock(din, d, eps_r, slope))
            din = 2 * d
        self.rndla_ds_stages = nn.ModuleList(blocks)
        self.rndla_up_stages = nn.ModuleList([
            RConv(a, b, 2, True, "lrelu", eps_r, slope=slope) for a, b in C.decoder_dims(cfg)])
        fin = ch + C.point_feat_dim(cfg)
        hid, eps_h = cfg["head_hidden"], cfg["head_bn_eps"]
        self.rgbd_seg_layer = make_head(fin, hid, cfg["n_classes"], eps_h)
        self.ctr_ofst_layer = make_head(fin, hid, 3, eps_h)
        self.kp_ofst_layer = make_head(fin, hid, cfg["n_kps"] * 3, eps_h)

    def forward(self, inputs):
        """inputs: nrm_angles [B,3,H,W] f32, cld_angle_nrm [B,9,N], choose [B,1,N] long,
        cld_xyz{i} [B,Ni,3], cld_nei_idx{i} [B,Ni,k], cld_sub_idx{i} [B,Ni/4,k],
        cld_interp_idx{i} [B,Ni,1] (long).  Returns a dict of intermediates."""
        out = {}
        img = inputs["nrm_angles"]
        bs, _, h, w = img.shape
        feats = self.swin_ffb(img, dump=out)
        for i, f in enumerate(feats):
            out["swin.out%d" % i] = f

        p = self.rndla_pre_stages(inputs["cld_angle_nrm"]).unsqueeze(3)
        out["rndla.fc0"] = p
        skips = []
        nl = len(self.rndla_ds_stages)
        for i in range(nl):
            e = self.rndla_ds_stages[i](p, inputs["cld_xyz%d" % i], inputs["cld_nei_idx%d" % i])
            out["rndla.enc%d" % i] = e
            p = random_sample(e, inputs["cld_sub_idx%d" % i])
            out["rndla.pool%d" % i] = p
            if i == 0:
                skips.append(e)
            skips.append(p)

        up = self.psp_head(feats, dump=out)
        out["uper.out"] = up

        nu = len(self.rndla_up_stages)
        for j in range(nu - 1):
            u = nearest_interpolation(p, inputs["cld_interp_idx%d" % (nu - j - 1)])
            p = self.rndla_up_stages[j](torch.cat([skips[-j - 2], u], dim=1))
            out["rndla.dec%d" % j] = p
        u = nearest_interpolation(p, inputs["cld_interp_idx0"])
        p = self.rndla_up_stages[nu - 1](torch.cat([skips[0], u], dim=1)).squeeze(-1)
        out["rndla.dec%d" % (nu - 1)] = p

        di = up.shape[1]
        full = resize(up, (h, w)).view(bs, di, -1)
        emb = torch.gather(full, 2, inputs["choose"].expand(-1, di, -1)).contiguous()
        out["img.nrm_emb_c"] = emb
        rgbd = torch.cat([emb, p], dim=1)
        out["fuse.rgbd_emb"] = rgbd

        n = rgbd.shape[2]
        out["head.pred_rgbd_segs"] = self.rgbd_seg_layer(rgbd)
        out["head.pred_ctr_ofs"] = self.ctr_ofst_layer(rgbd).view(bs, 1, 3, n).permute(0, 1, 3, 2).contiguous()
        out["head.pred_kp_ofs"] = self.kp_ofst_layer(rgbd).view(bs, self.cfg["n_kps"], 3, n).permute(0, 1, 3, 2).contiguous()
        return out

    def head_hidden(self, rgbd):
        """Outputs of the 3rd hidden layer of each head (used to fit the last layers)."""
        return {name: getattr(self, name)[:3](rgbd) for name in ("rgbd_seg_layer", "ctr_ofst_layer", "kp_ofst_layer")}


def count_parameters(model):
    return sum(p.numel() for p in model.parameters())
