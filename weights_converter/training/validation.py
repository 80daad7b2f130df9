"""The validation score train.py picks its weights by: a pose proxy computed in torch, no vkpose.

The validation frames are the first N frames `make_testset.py --stream validation --seed S`
renders (the training seed, the validation stream; the target at least 20 % visible), so the
score is measured on frames no training step sees, and the test stream stays untouched.

Per frame: the points the network segments as the target vote for the 8 keypoints and the
centre (point - predicted offset); each vote cloud's centre is found by a few mean-shift steps
(Gaussian kernel of the config's meanshift_bw) from its mean, the pose is the least-squares
(Kabsch) fit of the model keypoints to them, and ADD (ADD-S for the symmetric eggbox and glue)
is measured on (about 1,000 of) the mesh vertices. It mirrors the pipeline vkpose runs (MeanShift +
Kabsch on the segmented votes) closely enough to rank checkpoints; `vkpose eval` gives the figures.

score: {"acc": fraction of frames with ADD(S) < 0.1 d, "mean_add_d": mean of min(ADD(S) / d, 1),
"kp_loss": mean per-frame keypoint offset loss}; higher acc is better, then lower mean_add_d.
"""
import itertools

import numpy as np
import torch

from weights_converter.training import losses
from weights_converter.training import make_testset
from weights_converter.training import synth
from weights_converter.training import train_data
from weights_converter.reference import render as R

MIN_VISIB = 0.2          # make_testset.py's default
SYMMETRIC = (10, 11)     # eggbox, glue: ADD-S
MESH_POINTS = 1000       # about this many mesh vertices measure ADD


def frame_job(job):
    """Validation draw `draw` as a network frame, or None when make_testset skips it."""
    cfg, seed, draw, target = job
    f = make_testset.heldout_draw(seed, synth.VALIDATION, draw, target, cfg["img_w"], cfg["img_h"], MIN_VISIB)
    return None if f is None else train_data.heldout_sample(cfg, *f, point_seed=draw)


def validation_frames(run_ahead, cfg, seed, target, count):
    """The first `count` validation frames; run_ahead(fn, jobs) yields fn(job) in job order."""
    out = []
    jobs = ((cfg, seed, draw, target) for draw in itertools.count())
    for f in run_ahead(frame_job, jobs):
        if f is not None:
            out.append(f)
        if len(out) == count:
            return out


def vote_centres(pts, ofs, on, bandwidth, steps=10):
    """Robust centre of each keypoint's votes pts - ofs over the points `on`: their mean, then
    `steps` Gaussian-weighted means. pts [B, N, 3], ofs [B, K, N, 3], on [B, N] -> [B, K, 3]."""
    votes = pts[:, None] - ofs
    w = on[:, None, :].to(pts.dtype)
    c = (votes * w[..., None]).sum(2) / w.sum(2).clamp_min(1)[..., None]
    for _ in range(steps):
        k = w * torch.exp(-((votes - c[:, :, None]) ** 2).sum(-1) / (2 * bandwidth ** 2))
        c = (votes * k[..., None]).sum(2) / k.sum(2).clamp_min(1e-12)[..., None]
    return c


def kabsch(src, dst):
    """R [B, 3, 3], t [B, 3] minimising |R src + t - dst|^2: src [K, 3], dst [B, K, 3]."""
    src = src.expand_as(dst)
    cs, cd = src.mean(1, keepdim=True), dst.mean(1, keepdim=True)
    u, _, vh = torch.linalg.svd((src - cs).transpose(1, 2) @ (dst - cd))
    v = vh.transpose(1, 2)
    d = torch.ones(dst.shape[0], 3, dtype=dst.dtype, device=dst.device)
    d[:, 2] = torch.sign(torch.det(v @ u.transpose(1, 2)))
    rot = v @ torch.diag_embed(d) @ u.transpose(1, 2)
    return rot, (cd - cs @ rot.transpose(1, 2))[:, 0]


def add_error(rot, t, rot_gt, t_gt, verts, symmetric):
    """ADD (ADD-S when symmetric) in metres per frame: rot [B, 3, 3], t [B, 3], verts [V, 3]."""
    pred = verts @ rot.transpose(1, 2) + t[:, None]
    gt = verts @ rot_gt.transpose(1, 2) + t_gt[:, None]
    if symmetric:
        return torch.cdist(pred, gt).min(2)[0].mean(1)
    return (pred - gt).norm(dim=2).mean(1)


class Scorer:
    """The validation score of network outputs, for one object on one device."""

    def __init__(self, object_name, cfg, device):
        self.target = R.LM_OBJ[object_name]
        kps, ctr = train_data.object_keypoints(object_name, device)
        self.model_kps = torch.cat([kps, ctr[None]])                     # [9, 3]: keypoints, centre
        verts = R.load_ply(R.data_path("lmo", "models", "obj_%06d.ply" % self.target))[0] / 1000.0
        verts = verts[::max(1, len(verts) // MESH_POINTS)]
        self.verts = torch.tensor(verts, dtype=torch.float32, device=device)
        self.diameter = R.lm_diameters_m()[self.target]
        self.bandwidth = cfg["meanshift_bw"]

    def frame_errors(self, out, batch):
        """(ADD(S) / diameter per frame, keypoint offset loss per frame) of outputs on a batch."""
        on = out["head.pred_rgbd_segs"].float().argmax(1) == 1
        ofs = torch.cat([out["head.pred_kp_ofs"], out["head.pred_ctr_ofs"]], 1).float()
        centres = vote_centres(batch["cld_xyz0"], ofs, on, self.bandwidth)
        rot, t = kabsch(self.model_kps, centres)
        add = add_error(rot, t, batch["R"], batch["t_m"], self.verts, self.target in SYMMETRIC) / self.diameter
        add = torch.where(on.sum(1) >= 3, add, torch.full_like(add, float("inf")))
        kp = torch.stack([losses.offset_l1(out["head.pred_kp_ofs"][i:i + 1].float(), batch["kp_targ_ofst"][i:i + 1],
                                           batch["labels"][i:i + 1]) for i in range(len(add))])
        return add, kp

    @staticmethod
    def summary(add_d, kp):
        """The score dict from per-frame ADD(S)/d and keypoint losses (numpy)."""
        return {"acc": float(np.mean(add_d < 0.1)), "mean_add_d": float(np.mean(np.minimum(add_d, 1.0))),
                "kp_loss": float(np.mean(kp))}


def better(a, b):
    """Whether score a beats score b (None: no score yet)."""
    return b is None or (a["acc"], -a["mean_add_d"]) > (b["acc"], -b["mean_add_d"])
