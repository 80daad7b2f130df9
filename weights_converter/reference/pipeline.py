"""End-to-end reference run of one frame and the golden tensor naming
(documented in weights_converter/README.md)."""
import numpy as np
import torch

from . import postprocess as P
from . import preprocess as PP

NET_ORDER = (["swin.patch_embed"] + ["swin.out%d" % i for i in range(4)] +
             ["uper.psp_out", "uper.out", "img.nrm_emb_c", "rndla.fc0"] +
             ["rndla.%s%d" % (n, i) for i in range(4) for n in ("enc", "pool")] +
             ["rndla.dec%d" % j for j in range(4)] +
             ["fuse.rgbd_emb", "head.pred_rgbd_segs", "head.pred_ctr_ofs", "head.pred_kp_ofs"])


def postprocess(cfg, pre, out, objects):
    """objects: the vkpose.objects metadata list. Returns dict of post.* arrays."""
    seg = out["head.pred_rgbd_segs"][0]
    ctr_of = out["head.pred_ctr_ofs"][0]
    kp_of = out["head.pred_kp_ofs"][0]
    pc = pre["cld_angle_nrm"][0, :3].T
    bw = cfg["meanshift_bw"]
    if cfg["dataset"] == "ycb":
        kps = {o["class_index"]: (np.array(o["keypoints"]), np.array(o["center"])) for o in objects}
        rad = {o["class_index"]: o["radius"] for o in objects}
        r = P.poses_ycb(pc, seg, ctr_of, kp_of, kps, rad, bw)
        return {"post.mask": r["mask"], "post.mask_refined": r["mask_refined"], "post.class_ids": r["class_ids"],
                "post.kp3d": np.array(r["kp3d"]).reshape(-1, cfg["n_kps"] + 1, 3),
                "post.poses": np.array(r["poses"]).reshape(-1, 3, 4)}
    o = objects[0]
    r = P.poses_lm(pc, seg, ctr_of, kp_of, np.array(o["keypoints"]), np.array(o["center"]), bw)
    return {"post.mask": r["mask"], "post.mask_refined": r["mask"], "post.class_ids": np.array([1]),
            "post.kp3d": r["kp3d"][None], "post.poses": r["pose"][None]}


def golden_dict(cfg, pre, out, post):
    g = {}
    g["input.depth_raw"] = np.asarray(pre["depth_raw"]).astype(np.int32)
    g["input.camera"] = np.asarray(pre["camera"], np.float64)
    g["pre.depth_filled"] = (pre["depth_filled"].astype(np.int32) if cfg["dataset"] != "ycb"
                             else pre["depth_filled"].astype(np.float32))
    g["pre.normals"] = pre["normals"].astype(np.float32)
    g["pre.angles_deg"] = pre["angles_deg"].astype(np.float32)
    g["pre.nrm_angles"] = pre["nrm_angles"].astype(np.uint8)      # [1,3,H,W], Swin input = float(this)
    g["pre.choose"] = pre["choose"].astype(np.int32)
    g["pre.cld_angle_nrm"] = pre["cld_angle_nrm"].astype(np.float32)
    for i in range(4):
        g["pre.cld_xyz%d" % i] = pre["cld_xyz%d" % i].astype(np.float32)
        for n in ("nei_idx", "sub_idx", "interp_idx"):
            g["pre.cld_%s%d" % (n, i)] = pre["cld_%s%d" % (n, i)].astype(np.int32)
    for k in NET_ORDER:
        g["net." + k] = out[k].detach().numpy().astype(np.float32)
    g["post.mask"] = np.asarray(post["post.mask"]).astype(np.int32)
    g["post.mask_refined"] = np.asarray(post["post.mask_refined"]).astype(np.int32)
    g["post.class_ids"] = np.asarray(post["post.class_ids"]).astype(np.int32)
    g["post.kp3d"] = np.asarray(post["post.kp3d"]).astype(np.float32)
    g["post.poses"] = np.asarray(post["post.poses"]).astype(np.float32)
    return g


def run(model, cfg, depth_raw, K, seed, objects, choose=None, color=None):
    """Preprocess + forward + post-process; returns (golden-style dict, pre, out)."""
    pre = PP.preprocess(depth_raw, K, cfg, seed, choose=choose, color=color)
    model.eval()
    with torch.no_grad():
        out = model(PP.to_torch_inputs(pre))
    post = postprocess(cfg, pre, out, objects)
    return golden_dict(cfg, pre, out, post), pre, out
