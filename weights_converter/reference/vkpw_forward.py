"""SwinDePose forward computed ONLY from converted .vkpw tensors (GEMM layout,
BN folded), written the way a GPU engine consumes them: every conv/linear is
`X[M,K] @ W[K,N]` with K = (ky*kw + kx)*in + ci for k x k convs.  Used by the
tests to prove that the converter's layouts and BN folding reproduce the
PyTorch reference (model.py)."""
import torch
import torch.nn.functional as F

from .model import shift_attn_mask, rel_position_index_closed_form


class VkpwNet:
    def __init__(self, tensors, cfg):
        self.T = {k: torch.from_numpy(v).float() for k, v in tensors.items()}
        self.cfg = cfg
        self.rpi = rel_position_index_closed_form(cfg["window_size"]).reshape(-1)

    def w(self, n):
        return self.T[n]

    # ---- primitives -------------------------------------------------------
    def linear(self, x, p):
        y = x @ self.T[p + ".weight"]
        b = self.T.get(p + ".bias")
        return y if b is None else y + b

    def ln(self, x, p):
        return F.layer_norm(x, (x.shape[-1],), self.T[p + ".weight"], self.T[p + ".bias"], self.cfg["ln_eps"])

    def conv_kxk(self, x, p, k, stride=1, pad=0):
        """x [B,Cin,H,W]; weight [k,k,Cin,Cout] -> implicit GEMM."""
        Wt = self.T[p + ".weight"]
        B, Cin, H, W = x.shape
        cols = F.unfold(x, kernel_size=k, stride=stride, padding=pad)          # [B, Cin*k*k, L] (ci-major)
        L = cols.shape[-1]
        cols = cols.view(B, Cin, k * k, L).permute(0, 3, 2, 1).reshape(B, L, k * k * Cin)  # K=(ky*k+kx)*Cin+ci
        y = cols @ Wt.reshape(k * k * Cin, -1) + self.T[p + ".bias"]
        Ho = (H + 2 * pad - k) // stride + 1
        Wo = (W + 2 * pad - k) // stride + 1
        return y.transpose(1, 2).reshape(B, -1, Ho, Wo)

    def conv1x1_2d(self, x, p):
        y = torch.einsum("bchw,co->bohw", x, self.T[p + ".weight"])
        return y + self.T[p + ".bias"].view(1, -1, 1, 1)

    def pconv(self, x, p, act):
        """folded RandLA / head conv on [B,C,N] or [B,C,N,k]."""
        Wt, b = self.T[p + ".conv.weight"], self.T[p + ".conv.bias"]
        if x.dim() == 3:
            y = torch.einsum("bcn,co->bon", x, Wt) + b.view(1, -1, 1)
        else:
            y = torch.einsum("bcnk,co->bonk", x, Wt) + b.view(1, -1, 1, 1)
        if act == "lrelu":
            y = F.leaky_relu(y, self.cfg["randla_leaky_slope"])
        elif act == "relu":
            y = F.relu(y)
        return y

    # ---- Swin ---------------------------------------------------------------
    def block(self, x, hw, p, heads, shift):
        cfg = self.cfg
        ws = cfg["window_size"]
        B, L, Cc = x.shape
        H, W = hw
        y = self.ln(x, p + ".norm1").view(B, H, W, Cc)
        y = F.pad(y, (0, 0, 0, (-W) % ws, 0, (-H) % ws))
        Hp, Wp = y.shape[1:3]
        if shift:
            y = torch.roll(y, (-shift, -shift), (1, 2))
        win = y.view(B, Hp // ws, ws, Wp // ws, ws, Cc).permute(0, 1, 3, 2, 4, 5).reshape(-1, ws * ws, Cc)
        a = p + ".attn.w_msa"
        qkv = self.linear(win, a + ".qkv").view(win.shape[0], ws * ws, 3, heads, Cc // heads).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0] * (Cc // heads) ** -0.5, qkv[1], qkv[2]
        s = q @ k.transpose(-1, -2)
        tab = self.T[a + ".relative_position_bias_table"]
        s = s + tab[self.rpi].view(ws * ws, ws * ws, heads).permute(2, 0, 1).unsqueeze(0)
        if shift:
            m = shift_attn_mask(Hp, Wp, ws, shift, cfg["shift_mask_value"])
            s = (s.view(B, -1, heads, ws * ws, ws * ws) + m.unsqueeze(1).unsqueeze(0)).view(-1, heads, ws * ws, ws * ws)
        o = (s.softmax(-1) @ v).transpose(1, 2).reshape(-1, ws * ws, Cc)
        o = self.linear(o, a + ".proj")
        o = o.view(B, Hp // ws, Wp // ws, ws, ws, Cc).permute(0, 1, 3, 2, 4, 5).reshape(B, Hp, Wp, Cc)
        if shift:
            o = torch.roll(o, (shift, shift), (1, 2))
        x = x + o[:, :H, :W, :].reshape(B, L, Cc)
        h = F.gelu(self.linear(self.ln(x, p + ".norm2"), p + ".ffn.layers.0.0"))
        return x + self.linear(h, p + ".ffn.layers.1")

    def swin(self, img, out):
        cfg = self.cfg
        ps = cfg["patch_size"]
        img = F.pad(img, (0, (-img.shape[3]) % ps, 0, (-img.shape[2]) % ps))
        x = self.conv_kxk(img, "swin_ffb.patch_embed.projection", ps, stride=ps)
        hw = tuple(x.shape[2:])
        x = self.ln(x.flatten(2).transpose(1, 2), "swin_ffb.patch_embed.norm")
        out["swin.patch_embed"] = x.transpose(1, 2).reshape(1, -1, *hw)
        feats = []
        n = len(cfg["depths"])
        for i in range(n):
            for b in range(cfg["depths"][i]):
                x = self.block(x, hw, "swin_ffb.stages.%d.blocks.%d" % (i, b), cfg["num_heads"][i],
                               cfg["window_size"] // 2 if b % 2 else 0)
            o = self.ln(x, "swin_ffb.norm%d" % i)
            feats.append(o.view(1, hw[0], hw[1], -1).permute(0, 3, 1, 2).contiguous())
            if i < n - 1:
                Cc = x.shape[-1]
                g = x.view(1, hw[0], hw[1], Cc).permute(0, 3, 1, 2)
                g = F.pad(g, (0, hw[1] % 2, 0, hw[0] % 2))
                H2, W2 = g.shape[2] // 2, g.shape[3] // 2
                # channel c*4 + (di*2+dj)
                g = g.view(1, Cc, H2, 2, W2, 2).permute(0, 2, 4, 1, 3, 5).reshape(1, H2 * W2, 4 * Cc)
                d = "swin_ffb.stages.%d.downsample" % i
                x = self.ln(g, d + ".norm") @ self.T[d + ".reduction.weight"]
                hw = (H2, W2)
        return feats

    def uper(self, feats, out):
        rs = lambda t, s: F.interpolate(t, size=tuple(s), mode="bilinear", align_corners=False)
        x = feats[-1]
        ppm = []
        for i, s in enumerate(self.cfg["uper_pool_scales"]):
            y = F.relu(self.conv1x1_2d(F.adaptive_avg_pool2d(x, s), "psp_head.psp_modules.%d.1.conv" % i))
            ppm.append(rs(y, x.shape[2:]))
        lat = [F.relu(self.conv1x1_2d(feats[i], "psp_head.lateral_convs.%d.conv" % i)) for i in range(len(feats) - 1)]
        psp = F.relu(self.conv_kxk(torch.cat([x] + ppm, 1), "psp_head.bottleneck.conv", 3, pad=1))
        out["uper.psp_out"] = psp
        lat.append(psp)
        for i in range(len(lat) - 1, 0, -1):
            lat[i - 1] = lat[i - 1] + rs(lat[i], lat[i - 1].shape[2:])
        outs = [F.relu(self.conv_kxk(lat[i], "psp_head.fpn_convs.%d.conv" % i, 3, pad=1)) for i in range(len(lat) - 1)]
        outs.append(lat[-1])
        outs = [outs[0]] + [rs(o, outs[0].shape[2:]) for o in outs[1:]]
        return F.relu(self.conv_kxk(torch.cat(outs, 1), "psp_head.fpn_bottleneck.conv", 3, pad=1))

    # ---- RandLA -------------------------------------------------------------
    @staticmethod
    def gather_pts(f, idx):
        """f [C,N], idx [M,k] -> [C,M,k]"""
        return f[:, idx.reshape(-1)].view(f.shape[0], *idx.shape)

    def att_pool(self, x, p):
        s = torch.einsum("cnk,co->onk", x, self.T[p + ".fc.weight"]).softmax(-1)
        y = (x * s).sum(-1, keepdim=True)
        return self.pconv(y.unsqueeze(0), p + ".mlp", "lrelu")[0]

    def drb(self, f, xyz, nei, p):
        """f [C,N,1] (no batch)."""
        f1 = self.pconv(f.unsqueeze(0), p + ".mlp1", "lrelu")[0]
        nx = xyz[nei]                                            # [N,k,3]
        tile = xyz.unsqueeze(1).expand_as(nx)
        rel = tile - nx
        dis = torch.sqrt((rel ** 2).sum(-1, keepdim=True))
        enc = torch.cat([dis, rel, tile, nx], -1).permute(2, 0, 1)   # [10,N,k]
        g = self.pconv(enc.unsqueeze(0), p + ".lfa.mlp1", "lrelu")[0]
        a1 = self.att_pool(torch.cat([self.gather_pts(f1[:, :, 0], nei), g], 0), p + ".lfa.att_pooling_1")
        g2 = self.pconv(g.unsqueeze(0), p + ".lfa.mlp2", "lrelu")[0]
        a2 = self.att_pool(torch.cat([self.gather_pts(a1[:, :, 0], nei), g2], 0), p + ".lfa.att_pooling_2")
        y = self.pconv(a2.unsqueeze(0), p + ".mlp2", None)[0] + self.pconv(f.unsqueeze(0), p + ".shortcut", None)[0]
        return F.leaky_relu(y, self.cfg["randla_leaky_slope"])

    def forward(self, inp):
        out = {}
        img = inp["nrm_angles"]
        h, w = img.shape[2:]
        feats = self.swin(img, out)
        for i, f in enumerate(feats):
            out["swin.out%d" % i] = f
        p = self.pconv(inp["cld_angle_nrm"], "rndla_pre_stages", "lrelu")[0].unsqueeze(-1)   # [8,N,1]
        out["rndla.fc0"] = p.unsqueeze(0)
        skips = []
        nl = len(self.cfg["randla_d_out"])
        for i in range(nl):
            e = self.drb(p, inp["cld_xyz%d" % i][0], inp["cld_nei_idx%d" % i][0], "rndla_ds_stages.%d" % i)
            out["rndla.enc%d" % i] = e.unsqueeze(0)
            p = self.gather_pts(e[:, :, 0], inp["cld_sub_idx%d" % i][0]).max(-1, keepdim=True)[0]
            out["rndla.pool%d" % i] = p.unsqueeze(0)
            if i == 0:
                skips.append(e)
            skips.append(p)
        up = self.uper(feats, out)
        out["uper.out"] = up
        for j in range(nl):
            idx = inp["cld_interp_idx%d" % (nl - j - 1)][0][:, 0]
            u = p[:, idx, :]
            p = self.pconv(torch.cat([skips[-j - 2] if j < nl - 1 else skips[0], u], 0).unsqueeze(0),
                           "rndla_up_stages.%d" % j, "lrelu")[0]
            out["rndla.dec%d" % j] = p.unsqueeze(0) if j < nl - 1 else p[:, :, 0].unsqueeze(0)
        pf = p[:, :, 0]
        full = F.interpolate(up, size=(h, w), mode="bilinear", align_corners=False).view(up.shape[1], -1)
        emb = full[:, inp["choose"][0, 0]]
        out["img.nrm_emb_c"] = emb.unsqueeze(0)
        rgbd = torch.cat([emb, pf], 0).unsqueeze(0)
        out["fuse.rgbd_emb"] = rgbd
        n = rgbd.shape[2]

        def head(name):
            y = rgbd
            for l in range(3):
                y = self.pconv(y, "%s.%d" % (name, l), "relu")
            return self.pconv(y, "%s.3" % name, None)
        out["head.pred_rgbd_segs"] = head("rgbd_seg_layer")
        out["head.pred_ctr_ofs"] = head("ctr_ofst_layer").view(1, 1, 3, n).permute(0, 1, 3, 2).contiguous()
        out["head.pred_kp_ofs"] = head("kp_ofst_layer").view(1, self.cfg["n_kps"], 3, n).permute(0, 1, 3, 2).contiguous()
        return out
