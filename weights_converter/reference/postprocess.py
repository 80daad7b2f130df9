"""Reference post-processing (official swin_de_pose/utils/pvn3d_eval_utils_kpls.py cal_frame_poses_lm / cal_frame_poses, utils/meanshift_pytorch.py): votes, blurring mean shift
(bw 0.04 m), centre-inlier filter, Kabsch with reflection fix, and the YCB
centre-cluster mask refinement.  torch float32 on CPU like the official
(CUDA) code; fully deterministic (ties in argmax -> lowest index, which is
what torch.max returns on CPU)."""
import math

import numpy as np
import torch


class MeanShiftTorch:
    """utils/meanshift_pytorch.py::MeanShiftTorch (blurring variant)."""

    def __init__(self, bandwidth=0.04, max_iter=300):
        self.bw = bandwidth
        self.stop = bandwidth * 1e-3
        self.max_iter = max_iter

    def fit(self, A):
        N, c = A.shape
        it = 0
        Cm = A.clone()
        while True:
            it += 1
            dis = torch.norm(Cm.reshape(1, N, c) - Cm.reshape(N, 1, c), dim=2)
            w = (torch.exp(-0.5 * (dis / self.bw) ** 2) / (self.bw * math.sqrt(2 * np.pi))).reshape(N, N, 1)
            new = torch.sum(w * Cm, dim=1) / torch.sum(w, dim=1)
            shift = torch.norm(new - Cm, dim=1)
            Cm = new
            if torch.max(shift) < self.stop or it > self.max_iter:
                break
        dis = torch.norm(Cm.view(N, 1, c) - Cm.view(1, N, c), dim=2)
        num_in = torch.sum(dis < self.bw, dim=1)
        _, idx = torch.max(num_in, 0)
        return Cm[idx, :], dis[idx] < self.bw


def best_fit_transform(A, B):
    """Kabsch / Arun with the reflection fix; returns [R|t] (3x4) mapping A -> B."""
    A = np.asarray(A)
    B = np.asarray(B)
    ca, cb = A.mean(0), B.mean(0)
    Hm = (A - ca).T @ (B - cb)
    U, S, Vt = np.linalg.svd(Hm)
    R = Vt.T @ U.T
    if np.linalg.det(R) < 0:
        Vt[-1, :] *= -1
        R = Vt.T @ U.T
    t = cb - R @ ca
    T = np.zeros((3, 4))
    T[:, :3] = R
    T[:, 3] = t
    return T


def _vote_object(pred_ctr, pred_kp, cls_msk, bw):
    ms = MeanShiftTorch(bandwidth=bw)
    ctr, lab = ms.fit(pred_ctr[cls_msk, :])
    if lab.sum() < 1:
        lab[0] = True
    kps = pred_kp[:, cls_msk, :][:, lab, :]
    out = torch.zeros(pred_kp.shape[0] + 1, 3)
    out[-1] = ctr
    for k in range(pred_kp.shape[0]):
        out[k], _ = ms.fit(kps[k])
    return out


def poses_lm(pcld, seg, ctr_of, kp_of, mesh_kps, mesh_ctr, bw=0.04):
    """cal_frame_poses_lm.  pcld [N,3]; seg [n_cls,N] logits; ctr_of [1,N,3]; kp_of [K,N,3].
    Returns dict(mask [N], kp3d [K+1,3], pose [3,4])."""
    pcld, seg, ctr_of, kp_of = (torch.as_tensor(np.asarray(x), dtype=torch.float32) for x in (pcld, seg, ctr_of, kp_of))
    mask = torch.max(seg, 0)[1]
    pred_ctr = pcld - ctr_of[0]
    pred_kp = pcld.view(1, -1, 3).repeat(kp_of.shape[0], 1, 1) - kp_of
    cls_msk = mask == 1
    if cls_msk.sum() < 1:
        return {"mask": mask.numpy(), "kp3d": np.zeros((kp_of.shape[0] + 1, 3), np.float32),
                "pose": np.identity(4)[:3, :]}
    kp3d = _vote_object(pred_ctr, pred_kp, cls_msk, bw).numpy()
    A = np.concatenate([np.asarray(mesh_kps), np.asarray(mesh_ctr).reshape(1, 3)], 0)
    return {"mask": mask.numpy(), "kp3d": kp3d, "pose": best_fit_transform(A, kp3d)}


def poses_ycb(pcld, seg, ctr_of, kp_of, mesh_kps_by_cls, radius_by_cls, bw=0.04, use_ctr_clus_flter=True):
    """cal_frame_poses (YCB multi-object path) incl. centre-cluster mask refinement.
    mesh_kps_by_cls: {cls_id: (kps [K,3], ctr [3])}; radius_by_cls: {cls_id: r (m)}."""
    pcld, seg, ctr_of, kp_of = (torch.as_tensor(np.asarray(x), dtype=torch.float32) for x in (pcld, seg, ctr_of, kp_of))
    mask = torch.max(seg, 0)[1]
    n_pts = pcld.shape[0]
    pred_ctr = pcld - ctr_of[0]
    pred_kp = pcld.view(1, n_pts, 3).repeat(kp_of.shape[0], 1, 1) - kp_of
    ids = np.unique(mask[mask > 0].numpy())
    refined = mask.clone()
    if use_ctr_clus_flter and len(ids):
        ctrs = []
        for cid in ids:
            c, _ = MeanShiftTorch(bw).fit(pred_ctr[mask == int(cid), :])
            ctrs.append(c.numpy())
        try:
            ctrs = torch.from_numpy(np.array(ctrs).astype(np.float32))
            d = torch.norm(pred_ctr.view(n_pts, 1, 3) - ctrs.view(1, -1, 3), dim=2)
            min_dis, min_idx = torch.min(d, dim=1)
            closest = torch.LongTensor(ids)[min_idx]
            new = mask.clone()
            for cid in ids:
                upd = (mask > 0) & (closest == int(cid)) & (min_dis < radius_by_cls[int(cid)] * 0.8)
                new[upd] = closest[upd]
            refined = new
        except Exception:      # the official code silently keeps the raw mask
            refined = mask
    res = {"mask": mask.numpy(), "mask_refined": refined.numpy(), "class_ids": ids.astype(np.int64),
           "kp3d": [], "poses": []}
    for cid in ids:
        m = refined == int(cid)
        if m.sum() < 1:
            res["kp3d"].append(np.zeros((kp_of.shape[0] + 1, 3), np.float32))
            res["poses"].append(np.identity(4)[:3, :])
            continue
        kp3d = _vote_object(pred_ctr, pred_kp, m, bw).numpy()
        kps, ctr = mesh_kps_by_cls[int(cid)]
        A = np.concatenate([np.asarray(kps), np.asarray(ctr).reshape(1, 3)], 0)
        res["kp3d"].append(kp3d)
        res["poses"].append(best_fit_transform(A, kp3d))
    return res


def rotation_error_deg(R1, R2):
    """geodesic angle; ||R1-R2||_F = 2*sqrt(2)*sin(theta/2) (robust for tiny angles)."""
    d = np.linalg.norm(np.asarray(R1, np.float64)[:3, :3] - np.asarray(R2, np.float64)[:3, :3])
    return float(np.degrees(2 * np.arcsin(min(1.0, d / (2 * np.sqrt(2))))))
