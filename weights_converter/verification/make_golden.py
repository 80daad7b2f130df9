#!/usr/bin/python3
"""Build a golden parity set for vkpose.

    make_golden.py --config tiny|lm|ycb --seed S --out DIR [--object driller] [--frame 3]

Writes to DIR:
  model.pth.tar       official-format training checkpoint with random, non-degenerate weights
  model.vkpw          its conversion (convert.py)
  depth.png           synthetic uint16 depth (LM: mm; YCB: 0.1 mm) of LM-O meshes over a floor
  color.png           (colour configs only) a synthetic RGB image of the same scene
  camera.json         fx, fy, cx, cy, width, height, depth unit
  choose.bin          the sampled pixel indices, int32 little-endian, N values
  golden.safetensors  inputs, intermediates and poses; names in ../README.md, "Tensor names in golden.safetensors"

Weights: Swin/UPerHead/RandLA/heads drawn from a seeded generator; BatchNorm
running statistics are first set to the batch statistics of this very frame
and then perturbed, affine parameters randomised, so activations stay O(1)
and BN folding is really exercised.  The last layer of each head is then
fitted by ridge least squares to the rendered ground truth (seg logits,
point-minus-centre / point-minus-keypoint offsets) so that voting and Kabsch
see realistic clusters and the final pose lands near the rendered pose.
"""
import argparse
import json
import os
import sys
import time

import cv2
import numpy as np
import torch

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter import checkpoint  # noqa: E402
from weights_converter.conversion import convert  # noqa: E402
from weights_converter import vkpw  # noqa: E402
from weights_converter.reference import config as C  # noqa: E402
from weights_converter.reference import model as M  # noqa: E402
from weights_converter.reference import pipeline  # noqa: E402
from weights_converter.reference import postprocess as P  # noqa: E402
from weights_converter.reference import preprocess as PP  # noqa: E402
from weights_converter.reference import render as R  # noqa: E402

LM_K = (572.4114, 573.57043, 325.2611, 242.04899)
YCB_K1 = (1066.778, 1067.487, 312.9869, 241.3109)
# LM-O object -> YCB class index used for the ycb golden (keypoints of that YCB class are
# attached rigidly to the rendered LM-O object; only the pipeline matters, not the shapes)
YCB_FOR_LMO = {1: 1, 5: 2, 6: 3, 8: 4, 9: 5, 10: 6, 11: 7, 12: 8}


def camera_for(cfg, target=None):
    """Full-size configs: the dataset camera.  Smaller images: a crop of the LineMod camera
    (same focal length) centred on the target object, so it covers many pixels."""
    if cfg["dataset"] == "ycb":
        return YCB_K1
    if (cfg["img_h"], cfg["img_w"]) == (480, 640) or target is None:
        return LM_K
    fx, fy, _, _ = LM_K
    c = target["t_mm"]
    return (fx, fy, cfg["img_w"] / 2.0 - fx * c[0] / c[2], cfg["img_h"] / 2.0 - fy * c[1] / c[2])


def synthetic_color(label, seed):
    """A colour image for colour-model parity sets: a per-object base colour with noise (uint8 RGB)."""
    rng = np.random.RandomState(seed + 1000)
    palette = rng.randint(0, 256, (256, 3))
    noise = rng.randint(-40, 41, label.shape + (3,))
    return np.clip(palette[label.astype(np.int64) % 256] + noise, 0, 255).astype(np.uint8)


# --------------------------------------------------------------------------- weights

def randomize(model, gen):
    def rn(shape, std):
        return torch.randn(shape, generator=gen) * std

    with torch.no_grad():
        for name, mod in model.named_modules():
            if isinstance(mod, torch.nn.Linear):
                mod.weight.copy_(rn(mod.weight.shape, mod.in_features ** -0.5))
                if mod.bias is not None:
                    mod.bias.copy_(rn(mod.bias.shape, 0.05))
            elif isinstance(mod, (torch.nn.Conv1d, torch.nn.Conv2d)):
                fan_in = mod.weight[0].numel()
                last = name.endswith(".3.conv") or name.endswith(".fc") or name.endswith("conv_seg")
                std = fan_in ** -0.5 if last or name.endswith("projection") else (2.0 / fan_in) ** 0.5
                mod.weight.copy_(rn(mod.weight.shape, std))
                if mod.bias is not None:
                    mod.bias.copy_(rn(mod.bias.shape, 0.05))
            elif isinstance(mod, torch.nn.LayerNorm):
                mod.weight.copy_(1.0 + rn(mod.weight.shape, 0.2))
                mod.bias.copy_(rn(mod.bias.shape, 0.1))
            elif isinstance(mod, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                mod.weight.copy_(0.5 + torch.rand(mod.weight.shape, generator=gen))
                mod.bias.copy_(rn(mod.bias.shape, 0.2))
                mod.running_mean.zero_()
                mod.running_var.fill_(1.0)
            elif isinstance(mod, M.WindowMSA):
                mod.relative_position_bias_table.copy_(rn(mod.relative_position_bias_table.shape, 0.3))


def calibrate_bn(model, inputs, gen):
    """running stats := batch stats of this frame, then perturbed (mean +-0.2 sd, var x[0.5,2])."""
    bns = [m for m in model.modules() if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d))]
    for m in bns:
        m.momentum = 1.0
        m.reset_running_stats()
    model.train()
    with torch.no_grad():
        model(inputs)
    model.eval()
    with torch.no_grad():
        for m in bns:
            sd = m.running_var.clamp_min(1e-12).sqrt()
            m.running_mean.add_(0.2 * sd * torch.randn(m.running_mean.shape, generator=gen))
            m.running_var.mul_(0.5 + 1.5 * torch.rand(m.running_var.shape, generator=gen))
            m.num_batches_tracked.fill_(int(torch.randint(100, 100000, (1,), generator=gen)))
            m.momentum = 0.1


def _ridge(X, Y, lam=1e-3, w=None):
    X = np.concatenate([X, np.ones((X.shape[0], 1))], 1)
    Xw = X if w is None else X * w[:, None]
    A = Xw.T @ X + lam * np.eye(X.shape[1]) * max(1.0, np.trace(Xw.T @ X) / X.shape[1])
    Wb = np.linalg.solve(A, Xw.T @ Y)
    return Wb[:-1], Wb[-1]


def fit_heads(model, out, point_cls, targets, balance=False):
    """Ridge fit of the 3 last head layers on the 3rd hidden layer's features.
    point_cls [N] class per point; targets: dict ctr [N,3], kp [K,N,3], fg [N] bool.
    balance: weight the segmentation fit by inverse class frequency (small objects)."""
    with torch.no_grad():
        hid = model.head_hidden(out["fuse.rgbd_emb"])
    ncls = model.cfg["n_classes"]
    fg = targets["fg"]

    def setw(name, W, b):
        conv = getattr(model, name)[3].conv
        conv.weight.copy_(torch.from_numpy(W.T.astype(np.float32)).view_as(conv.weight))
        conv.bias.copy_(torch.from_numpy(b.astype(np.float32)))

    with torch.no_grad():
        Xs = hid["rgbd_seg_layer"][0].T.double().numpy()
        Y = np.full((Xs.shape[0], ncls), -2.0)
        Y[np.arange(Xs.shape[0]), point_cls] = 2.0
        w = None
        if balance:
            counts = np.bincount(point_cls, minlength=ncls).astype(np.float64)
            w = 1.0 / np.maximum(counts[point_cls], 1.0)
        setw("rgbd_seg_layer", *_ridge(Xs, Y, w=w))
        if fg.sum() >= 4:
            Xc = hid["ctr_ofst_layer"][0].T.double().numpy()[fg]
            setw("ctr_ofst_layer", *_ridge(Xc, targets["ctr"][fg]))
            Xk = hid["kp_ofst_layer"][0].T.double().numpy()[fg]
            Yk = targets["kp"][:, fg, :].transpose(1, 0, 2).reshape(int(fg.sum()), -1)   # channel k*3+xyz
            setw("kp_ofst_layer", *_ridge(Xk, Yk))


# --------------------------------------------------------------------------- main

def build(cfg_name, seed, outdir, object_name="driller", frame=3, fit=True, log=print, balance=False):
    t0 = time.time()
    cfg = C.get_config(cfg_name)
    os.makedirs(outdir, exist_ok=True)
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    H, W = cfg["img_h"], cfg["img_w"]
    gts = R.scene_gt(frame)
    tgt = [g for g in gts if g["obj_id"] == R.LM_OBJ.get(object_name)]
    K = camera_for(cfg, tgt[0] if tgt and cfg["dataset"] != "ycb" else None)

    # ---- scene
    depth_mm, label, _ = R.render_scene(K, H, W, gts, floor=True, seed=seed)
    if cfg["dataset"] == "ycb":
        depth_raw = (depth_mm.astype(np.uint32) * 10).clip(0, 65535).astype(np.uint16)
        targets_obj = [g for g in gts]
    else:
        depth_raw = depth_mm
        tid = R.LM_OBJ[object_name]
        targets_obj = [g for g in gts if g["obj_id"] == tid]
        if not targets_obj:
            raise SystemExit("object %s not in frame %d" % (object_name, frame))
    log("render %.1fs" % (time.time() - t0))

    color = synthetic_color(label, seed) if cfg["image_modality"] == "rgb" else None

    # ---- preprocessing
    pre = PP.preprocess(depth_raw, K, cfg, seed, color=color)
    inputs = PP.to_torch_inputs(pre)
    choose = pre["choose"][0, 0]
    lab_pt = label.reshape(-1)[choose]
    log("preprocess %.1fs" % (time.time() - t0))

    # ---- keypoints of the targets in camera frame, per-point classes
    N = cfg["n_points"]
    pcld = pre["cld_angle_nrm"][0, :3].T.astype(np.float64)
    point_cls = np.zeros(N, np.int64)
    ctr_t = np.zeros((N, 3))
    kp_t = np.zeros((cfg["n_kps"], N, 3))
    objinfo = []
    for g in targets_obj:
        if cfg["dataset"] == "ycb":
            cid = YCB_FOR_LMO[g["obj_id"]]
            names, _ = R.ycb_classes()
            kps, ctr = R.ycb_keypoints(names[cid - 1])
        else:
            cid = 1
            kps, ctr = R.lm_keypoints(object_name)
        Rm, t = g["R"], g["t_mm"] / 1000.0
        m = lab_pt == g["obj_id"]
        point_cls[m] = cid
        ctr_t[m] = pcld[m] - (Rm @ ctr + t)
        kp_t[:, m, :] = pcld[m][None] - (kps @ Rm.T + t)[:, None, :]
        objinfo.append((cid, g["obj_id"], Rm, t, kps, ctr))

    # ---- weights
    model = M.SwinDePose(cfg)
    randomize(model, gen)
    calibrate_bn(model, inputs, gen)
    if fit:
        with torch.no_grad():
            out = model(inputs)
        fit_heads(model, out, point_cls, {"ctr": ctr_t, "kp": kp_t, "fg": point_cls > 0}, balance)
    log("weights %.1fs" % (time.time() - t0))
    with torch.no_grad():
        out = model(inputs)
    log("forward %.1fs" % (time.time() - t0))

    # ---- files (checkpoint + conversion first: post-processing uses the converter's object metadata)
    ckpath = os.path.join(outdir, "model.pth.tar")
    checkpoint.save(ckpath, model.state_dict())
    meta = convert.convert(ckpath, os.path.join(outdir, "model.vkpw"), cfg,
                           object_name if cfg["dataset"] != "ycb" else None,
                           image_input="rgb" if cfg["image_modality"] == "rgb" else "angles")
    objects = json.loads(meta["vkpose.objects"])

    # ---- post-processing
    post = pipeline.postprocess(cfg, pre, out, objects)
    cls_ids, poses, mask_ref = post["post.class_ids"], post["post.poses"], post["post.mask_refined"]
    log("postprocess %.1fs" % (time.time() - t0))

    # ---- files
    R.save_png_u16(os.path.join(outdir, "depth.png"), depth_raw)
    if color is not None:
        cv2.imwrite(os.path.join(outdir, "color.png"), color[:, :, ::-1])  # OpenCV writes BGR
    cam = {"fx": K[0], "fy": K[1], "cx": K[2], "cy": K[3], "width": W, "height": H,
           "depth_to_m": cfg["depth_to_m"], "config": cfg["name"], "seed": seed, "frame": frame,
           "object": object_name if cfg["dataset"] != "ycb" else None}
    with open(os.path.join(outdir, "camera.json"), "w") as f:
        json.dump(cam, f, indent=1)
    choose.astype("<i4").tofile(os.path.join(outdir, "choose.bin"))

    g = pipeline.golden_dict(cfg, pre, out, post)
    g["gt.point_cls"] = point_cls.astype(np.int32)
    gt_ids = np.array([c for c, *_ in objinfo], np.int32)
    gt_poses = np.array([np.concatenate([Rm, t[:, None]], 1) for _, _, Rm, t, _, _ in objinfo], np.float32)
    g["gt.class_ids"] = gt_ids
    g["gt.poses"] = gt_poses.reshape(-1, 3, 4)
    meta = {"vkpose.golden": "1", "vkpose.config": json.dumps(cfg, sort_keys=True), "seed": str(seed),
            "frame": str(frame), "object": str(object_name if cfg["dataset"] != "ycb" else ""),
            "generator": "weights_converter/verification/make_golden.py"}
    vkpw.save(os.path.join(outdir, "golden.safetensors"), g, meta)

    # summary
    for i, cid in enumerate(cls_ids):
        j = np.nonzero(gt_ids == cid)[0]
        if len(j):
            rerr = P.rotation_error_deg(poses[i], gt_poses[j[0]])
            terr = np.linalg.norm(poses[i][:, 3] - gt_poses[j[0]][:, 3]) * 1000
            log("class %d: pose error %.2f deg, %.1f mm (%d points predicted)" % (cid, rerr, terr, int((mask_ref == cid).sum())))
    log("done in %.1fs -> %s" % (time.time() - t0, outdir))
    return g


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", required=True, choices=sorted(C.CONFIGS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--object", default="driller", help="LineMod target object (LM-style configs)")
    ap.add_argument("--frame", type=int, default=3, help="LM-O test scene 000002 image id")
    ap.add_argument("--no-fit", action="store_true", help="keep the last head layers random")
    ap.add_argument("--balance-seg", action="store_true",
                    help="class-balanced segmentation fit (for small objects, e.g. the bundled example)")
    a = ap.parse_args(argv)
    build(a.config, a.seed, a.out, a.object, a.frame, not a.no_fit, balance=a.balance_seg)
    return 0


if __name__ == "__main__":
    sys.exit(main())
