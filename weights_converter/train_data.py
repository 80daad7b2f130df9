"""Training frames: a synth.py scene through the project's preprocessing, with the official labels.

A frame is stored once, as an uncompressed npz in the cache directory (`frame_%06d.npz`, written
atomically), and read back by `load_batch`. Labels follow the official LineMod loader
(`get_pose_gt_info`): a sampled point is class 1 where the render shows the target there, and
for those points the targets are point - keypoint (8 keypoints) and point - centre, in metres,
camera frame; all other points get zero offsets (and no weight in the offset loss).
"""
import os

import numpy as np
import torch

import synth
from reference import preprocess as PP
from reference import render as R


def targets(cld, labels, R_m2c, t_m, kps, ctr):
    """Official offsets: [N, n_kps, 3] point - keypoint and [N, 3] point - centre on object points."""
    kp_cam = kps @ R_m2c.T + t_m
    ctr_cam = ctr @ R_m2c.T + t_m
    on = (labels > 0)[:, None]
    kp_of = (cld[:, None, :] - kp_cam[None]) * on[:, :, None]
    ctr_of = (cld - ctr_cam) * on
    return kp_of.astype(np.float32), ctr_of.astype(np.float32)


def make_frame(cfg, seed, index, target_id, stream=synth.TRAIN):
    """Render scene (seed, index) and preprocess it: the dict stored in the cache."""
    depth, label, scene = synth.scene(seed, index, stream, target_id, cfg["img_w"], cfg["img_h"])
    pre = PP.preprocess(depth, scene["K"], cfg, seed=index)
    choose = pre["choose"][0, 0]
    t = scene["objects"][0]
    out = {"nrm_angles": pre["nrm_angles_u8"].transpose(2, 0, 1).copy(),
           "cld_angle_nrm": pre["cld_angle_nrm"][0], "choose": choose.astype(np.int32),
           "labels": (label.reshape(-1)[choose] == target_id).astype(np.uint8),
           "R": t["R"], "t_m": t["t_mm"] / 1000.0}
    for i in range(len(cfg["randla_sub_ratio"])):
        out["nei%d" % i] = pre["cld_nei_idx%d" % i][0].astype(np.int32)
        out["interp%d" % i] = pre["cld_interp_idx%d" % i][0].astype(np.int32)
    return out


def frame_path(cache, index):
    return os.path.join(cache, "frame_%06d.npz" % index)


def write_frame(cache, index, frame):
    tmp = frame_path(cache, index) + ".%d.partial.npz" % os.getpid()   # two generators may race
    np.savez(tmp, **frame)
    os.replace(tmp, frame_path(cache, index))


def generate(cfg, seed, target_id, cache, indices):
    """Fill the cache (skipping frames already there); run in a background process by train.py."""
    import cv2
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    for i in indices:
        if not os.path.exists(frame_path(cache, i)):
            write_frame(cache, i, make_frame(cfg, seed, i, target_id))


def load_batch(cfg, cache, indices, object_name):
    """Network inputs and official targets (torch, batch-first) for cached frames `indices`."""
    kps, ctr = R.lm_keypoints(object_name)
    frames = [np.load(frame_path(cache, i)) for i in indices]
    b = {"nrm_angles": torch.from_numpy(np.stack([f["nrm_angles"] for f in frames]).astype(np.float32)),
         "cld_angle_nrm": torch.from_numpy(np.stack([f["cld_angle_nrm"] for f in frames])),
         "choose": torch.from_numpy(np.stack([f["choose"][None] for f in frames]).astype(np.int64))}
    n = cfg["n_points"]
    for i, r in enumerate(cfg["randla_sub_ratio"]):
        b["cld_xyz%d" % i] = b["cld_angle_nrm"][:, :3, :n].transpose(1, 2).contiguous()
        nei = torch.from_numpy(np.stack([f["nei%d" % i] for f in frames]).astype(np.int64))
        b["cld_nei_idx%d" % i] = nei
        b["cld_sub_idx%d" % i] = nei[:, :n // r].contiguous()
        b["cld_interp_idx%d" % i] = torch.from_numpy(np.stack([f["interp%d" % i] for f in frames]).astype(np.int64))
        n //= r
    kp_of, ctr_of = zip(*[targets(f["cld_angle_nrm"][:3].T.astype(np.float64), f["labels"], f["R"], f["t_m"], kps, ctr)
                          for f in frames])
    b["labels"] = torch.from_numpy(np.stack([f["labels"] for f in frames]).astype(np.int64))
    b["kp_targ_ofst"] = torch.from_numpy(np.stack(kp_of))
    b["ctr_targ_ofst"] = torch.from_numpy(np.stack(ctr_of))
    return b
