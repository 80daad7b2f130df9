"""Training frames: a synth.py scene through the project's preprocessing, with the official labels.

A training sample is frame `index` of the training stream at `epoch`: the frame's noiseless render
and label map (synth.clean_render, rendered once and cached as `clean_%06d.npz` in the cache
directory, written atomically) through synth's sensor model with the generator
synth.sensor_rng(seed, index, TRAIN, epoch), then the preprocessing (reference/preprocess.py)
with the point sampling seeded by (seed, index, epoch): every reuse of a frame sees new sensor
noise, drop-outs and sampled points, at the cost of the sensor model and the preprocessing only.

Labels follow the official LineMod loader (`get_pose_gt_info`): a sampled point is class 1 where
the render shows the target there, and for those points the targets are point - keypoint (8
keypoints) and point - centre, in metres, camera frame; all other points get zero offsets (and
no weight in the offset loss). Samples are dicts of compact numpy arrays (`stack` batches them
as torch tensors of the same dtypes); `network_batch` turns a stacked batch, on any device, into
the network's inputs and the targets.
"""
import os

import numpy as np
import torch

from weights_converter.training import synth
from weights_converter.reference import preprocess as PP
from weights_converter.reference import render as R


def clean_frame(cfg, seed, index, target_id, stream=synth.TRAIN):
    """The noiseless render of scene (seed, index, stream) and what its labels need."""
    scene, _ = synth.draw(seed, index, stream, target_id, cfg["img_w"], cfg["img_h"])
    depth, label = synth.clean_render(scene, cfg["img_w"], cfg["img_h"])
    t = scene["objects"][0]
    return {"depth": depth.astype(np.float32), "label": label.astype(np.uint8), "K": np.array(scene["K"]),
            "R": t["R"], "t_m": t["t_mm"] / 1000.0}


def clean_path(cache, index):
    return os.path.join(cache, "clean_%06d.npz" % index)


def cached_clean_frame(cache, cfg, seed, index, target_id):
    """clean_frame of the training stream, read from the cache or rendered into it."""
    path = clean_path(cache, index)
    if os.path.exists(path):
        with np.load(path) as f:
            return dict(f)
    frame = clean_frame(cfg, seed, index, target_id)
    tmp = path + ".%d.partial.npz" % os.getpid()       # two workers may render the same frame
    np.savez(tmp, **frame)
    os.replace(tmp, path)
    return frame


def network_frame(cfg, depth, label, K, R_m2c, t_m, target_id, point_seed):
    """A sensor depth image through the preprocessing, with the point labels and the target pose."""
    pre = PP.preprocess(depth, K, cfg, seed=point_seed)
    choose = pre["choose"][0, 0]
    out = {"nrm_angles": pre["nrm_angles_u8"].transpose(2, 0, 1).copy(),
           "cld_angle_nrm": pre["cld_angle_nrm"][0], "choose": choose.astype(np.int32),
           "labels": (label.reshape(-1)[choose] == target_id).astype(np.uint8),
           "R": np.asarray(R_m2c, np.float32), "t_m": np.asarray(t_m, np.float32)}
    for i in range(len(cfg["randla_sub_ratio"])):
        out["nei%d" % i] = pre["cld_nei_idx%d" % i][0].astype(np.int32)
        out["interp%d" % i] = pre["cld_interp_idx%d" % i][0].astype(np.int32)
    return out


def training_sample(cfg, seed, index, epoch, target_id, cache):
    """Frame `index` of the training stream as seen at `epoch` (sensor effects and points redrawn)."""
    c = cached_clean_frame(cache, cfg, seed, index, target_id)
    depth = synth.sensor_model(c["depth"], synth.sensor_rng(seed, index, synth.TRAIN, epoch))
    return network_frame(cfg, depth, c["label"], c["K"], c["R"], c["t_m"], target_id, [seed, index, epoch])


def heldout_sample(cfg, depth, label, scene, point_seed):
    """A rendered held-out frame (make_testset's depth, label, scene) as a network frame."""
    t = scene["objects"][0]
    return network_frame(cfg, depth, label, scene["K"], t["R"], t["t_mm"] / 1000.0, t["obj_id"], point_seed)


def stack(frames):
    """Frames (dicts of numpy arrays) -> dict of batch-first torch tensors of the same dtypes."""
    return {k: torch.from_numpy(np.stack([f[k] for f in frames])) for k in frames[0]}


def offset_targets(cld, labels, R_m2c, t_m, kps, ctr):
    """Official offsets on the object points (zero elsewhere): [B, N, n_kps, 3] point - keypoint
    and [B, N, 3] point - centre. cld [B, N, 3] m, labels [B, N], R_m2c [B, 3, 3], t_m [B, 3],
    kps [n_kps, 3] and ctr [3] in the model frame (m)."""
    kp_cam = kps @ R_m2c.transpose(1, 2) + t_m[:, None]                  # [B, n_kps, 3]
    ctr_cam = ctr[None] @ R_m2c.transpose(1, 2) + t_m[:, None]           # [B, 1, 3]
    on = (labels > 0)[:, :, None].to(cld.dtype)
    return (cld[:, :, None] - kp_cam[:, None]) * on[..., None], (cld - ctr_cam) * on


def object_keypoints(object_name, device=None):
    """The object's 8 keypoints [8, 3] and centre [3] (model frame, m) as float32 tensors."""
    kps, ctr = R.lm_keypoints(object_name)
    return (torch.tensor(kps, dtype=torch.float32, device=device),
            torch.tensor(ctr, dtype=torch.float32, device=device))


def network_batch(cfg, raw, kps, ctr):
    """Network inputs and official targets from a stacked batch `raw`, on raw's device."""
    b = {"nrm_angles": raw["nrm_angles"].float(), "cld_angle_nrm": raw["cld_angle_nrm"],
         "choose": raw["choose"].long()[:, None]}
    n = cfg["n_points"]
    for i, r in enumerate(cfg["randla_sub_ratio"]):
        b["cld_xyz%d" % i] = b["cld_angle_nrm"][:, :3, :n].transpose(1, 2).contiguous()
        nei = raw["nei%d" % i].long()
        b["cld_nei_idx%d" % i] = nei
        b["cld_sub_idx%d" % i] = nei[:, :n // r].contiguous()
        b["cld_interp_idx%d" % i] = raw["interp%d" % i].long()
        n //= r
    b["labels"] = raw["labels"].long()
    b["kp_targ_ofst"], b["ctr_targ_ofst"] = offset_targets(b["cld_xyz0"], b["labels"], raw["R"], raw["t_m"], kps, ctr)
    b["R"], b["t_m"] = raw["R"], raw["t_m"]
    return b
