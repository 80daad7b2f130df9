"""Synthetic depth scenes: numpy z-buffer of real LM-O meshes over a floor plane.

Meshes: tests/data/lmo/models/obj_0000XX.ply (mm).  Poses: BOP
scene_gt.json of LM-O test scene 000002.  Everything is deterministic given
(frame, camera, seed); the seed only drives the simulated sensor drop-outs.
"""
import json
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "..", "tests", "data"))

LM_OBJ = {"ape": 1, "benchvise": 2, "cam": 4, "can": 5, "cat": 6, "driller": 8, "duck": 9,
          "eggbox": 10, "glue": 11, "holepuncher": 12, "iron": 13, "lamp": 14, "phone": 15}
LM_NAME = {v: k for k, v in LM_OBJ.items()}
LMO_IDS = [1, 5, 6, 8, 9, 10, 11, 12]

_MESH_CACHE = {}


def data_path(*p):
    return os.path.join(DATA, *p)


def load_ply(path):
    """ASCII BOP ply -> (vertices [V,3] float64 mm, faces [F,3] int64)."""
    if path in _MESH_CACHE:
        return _MESH_CACHE[path]
    with open(path, "rb") as f:
        nv = nf = 0
        props = 0
        while True:
            line = f.readline().decode("ascii").strip()
            if line.startswith("format") and "ascii" not in line:
                raise ValueError("%s: only ascii ply supported" % path)
            if line.startswith("element vertex"):
                nv = int(line.split()[-1])
            elif line.startswith("element face"):
                nf = int(line.split()[-1])
            elif line.startswith("property") and nf == 0:
                props += 1
            elif line == "end_header":
                break
        body = f.read().split(b"\n")
    verts = np.array([l.split()[:3] for l in body[:nv]], dtype=np.float64)
    faces = np.array([l.split()[1:4] for l in body[nv:nv + nf]], dtype=np.int64)
    _MESH_CACHE[path] = (verts, faces)
    return verts, faces


def scene_gt(frame=3, scene="000002"):
    with open(data_path("lmo", "test", scene, "scene_gt.json")) as f:
        gt = json.load(f)[str(frame)]
    out = []
    for g in gt:
        R = np.array(g["cam_R_m2c"], np.float64).reshape(3, 3)
        t = np.array(g["cam_t_m2c"], np.float64)
        out.append({"obj_id": int(g["obj_id"]), "R": R, "t_mm": t})
    return out


def _raster(zbuf, ids, tri_uv, tri_z, tid, W, H):
    """Scatter triangles (projected) into the z-buffer. tri_uv [T,3,2], tri_z [T,3]."""
    umin = np.clip(np.ceil(tri_uv[:, :, 0].min(1)), 0, W - 1).astype(np.int64)
    umax = np.clip(np.floor(tri_uv[:, :, 0].max(1)), 0, W - 1).astype(np.int64)
    vmin = np.clip(np.ceil(tri_uv[:, :, 1].min(1)), 0, H - 1).astype(np.int64)
    vmax = np.clip(np.floor(tri_uv[:, :, 1].max(1)), 0, H - 1).astype(np.int64)
    ok = (umax >= umin) & (vmax >= vmin) & (tri_uv[:, :, 0].max(1) >= 0) & (tri_uv[:, :, 0].min(1) <= W - 1) \
        & (tri_uv[:, :, 1].max(1) >= 0) & (tri_uv[:, :, 1].min(1) <= H - 1)
    bw = umax - umin + 1
    bh = vmax - vmin + 1
    for S in (2, 4, 8, 16, 32, 64, 128, 1024):
        sel = ok & (np.maximum(bw, bh) <= S)
        ok &= ~sel
        idx = np.nonzero(sel)[0]
        for b in range(0, len(idx), max(1, 200000 // (S * S))):
            tt = idx[b:b + max(1, 200000 // (S * S))]
            gu, gv = np.meshgrid(np.arange(S), np.arange(S))
            pu = umin[tt, None] + gu.reshape(1, -1)
            pv = vmin[tt, None] + gv.reshape(1, -1)
            a, bb, c = tri_uv[tt, 0], tri_uv[tt, 1], tri_uv[tt, 2]
            den = (bb[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - bb[:, 0]) * (a[:, 1] - c[:, 1])
            good = np.abs(den) > 1e-12
            den = np.where(good, den, 1.0)[:, None]
            l0 = ((bb[:, 1] - c[:, 1])[:, None] * (pu - c[:, 0, None]) + (c[:, 0] - bb[:, 0])[:, None] * (pv - c[:, 1, None])) / den
            l1 = ((c[:, 1] - a[:, 1])[:, None] * (pu - c[:, 0, None]) + (a[:, 0] - c[:, 0])[:, None] * (pv - c[:, 1, None])) / den
            l2 = 1.0 - l0 - l1
            inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & good[:, None] & (pu <= umax[tt, None]) & (pv <= vmax[tt, None])
            iz = l0 / tri_z[tt, 0, None] + l1 / tri_z[tt, 1, None] + l2 / tri_z[tt, 2, None]
            z = 1.0 / np.where(inside, iz, 1.0)
            pix = (pv * W + pu)[inside]
            zz = z[inside]
            if len(pix) == 0:
                continue
            np.minimum.at(zbuf, pix, zz)
            # id of the winning surface: assigned in a second pass below
            ids.append((pix, zz, np.broadcast_to(tid[tt, None], inside.shape)[inside]))


def render_scene(K, H, W, objects, floor=True, seed=0, dropout=0.02, far_mm=2000.0):
    """objects: list of dicts {obj_id, R, t_mm}. Returns (depth uint16 mm, label int32
    (LM obj id per pixel, 0 = floor/none), floor plane (n, c))."""
    fx, fy, cx, cy = K
    zbuf = np.full(H * W, np.inf)
    ids = []
    all_pts = []
    for o in objects:
        v, f = load_ply(data_path("lmo", "models", "obj_%06d.ply" % o["obj_id"]))
        p = v @ o["R"].T + o["t_mm"]
        all_pts.append(p)
        tri = p[f]                                        # [F,3,3]
        keep = tri[:, :, 2].min(1) > 10
        tri = tri[keep]
        uv = np.stack([fx * tri[:, :, 0] / tri[:, :, 2] + cx, fy * tri[:, :, 1] / tri[:, :, 2] + cy], -1)
        _raster(zbuf, ids, uv, tri[:, :, 2], np.full(len(tri), o["obj_id"]), W, H)
    label = np.zeros(H * W, np.int32)
    for pix, zz, tid in ids:
        win = zz <= zbuf[pix]
        label[pix[win]] = tid[win]
    plane = None
    if floor and objects:
        # table normal ~ the models' +z axis (LineMod objects stand upright), pointing to the camera
        n = np.mean([o["R"][:, 2] for o in objects], axis=0)
        n /= np.linalg.norm(n)
        if n[2] > 0:
            n = -n
        pts = np.concatenate(all_pts)
        c = float((pts @ n).min())                         # plane n.p = c touches the lowest point
        vv, uu = np.mgrid[0:H, 0:W]
        dirs = np.stack([(uu - cx) / fx, (vv - cy) / fy, np.ones_like(uu, dtype=np.float64)], -1).reshape(-1, 3)
        den = dirs @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            zf = np.where(np.abs(den) > 1e-9, c / den, np.inf)
        zf = np.where((zf > 0) & (zf < far_mm), zf, np.inf)
        closer = zf < zbuf
        label[closer] = 0
        zbuf = np.minimum(zbuf, zf)
        plane = (n, c)
    depth = np.where(np.isfinite(zbuf), np.round(zbuf), 0).astype(np.float64)
    rng = np.random.RandomState(seed + 7919)
    if dropout > 0:
        holes = rng.rand(H * W) < dropout                  # sensor drop-outs
        depth[holes] = 0
        for _ in range(6):                                 # a few rectangular holes
            hh, ww = rng.randint(2, max(3, H // 30)), rng.randint(2, max(3, W // 30))
            r0, c0 = rng.randint(0, H - hh), rng.randint(0, W - ww)
            d2 = depth.reshape(H, W)
            d2[r0:r0 + hh, c0:c0 + ww] = 0
    depth = np.clip(depth, 0, 65535).astype(np.uint16).reshape(H, W)
    return depth, label.reshape(H, W), plane


def lm_keypoints(name):
    kps = np.loadtxt(data_path("linemod", "keypoints", "%s_8_kps.txt" % name))
    ctr = np.loadtxt(data_path("linemod", "keypoints", "%s_corners.txt" % name)).mean(0)
    return kps, ctr


def lm_diameters_m():
    d = {}
    with open(data_path("linemod", "models_info.yml")) as f:
        for line in f:
            if ":" in line and "diameter" in line:
                oid = int(line.split(":")[0])
                d[oid] = float(line.split("diameter:")[1].split(",")[0]) / 1000.0
    return d


def ycb_classes():
    with open(data_path("ycbv", "dataset_config", "classes.txt")) as f:
        names = [l.strip() for l in f if l.strip()]
    with open(data_path("ycbv", "dataset_config", "radius.txt")) as f:
        radius = [float(l) for l in f if l.strip()]
    return names, radius


def ycb_keypoints(name):
    kps = np.loadtxt(data_path("ycbv", "keypoints", "%s_8_kps.txt" % name))
    ctr = np.loadtxt(data_path("ycbv", "keypoints", "%s_corners.txt" % name)).mean(0)
    return kps, ctr


def ycb_diameter_m(name):
    """max pairwise distance of points.xyz (all pairs, Gram-matrix form)."""
    p = np.loadtxt(data_path("ycbv", "models", name, "points.xyz"))
    sq = (p * p).sum(1)
    d2 = sq[:, None] + sq[None, :] - 2.0 * (p @ p.T)
    return float(np.sqrt(max(d2.max(), 0.0)))


def save_png_u16(path, img):
    import cv2
    if not cv2.imwrite(path, np.asarray(img, np.uint16)):
        raise IOError("cannot write %s" % path)


def load_png_u16(path):
    import cv2
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise IOError("cannot read depth image %s" % path)
    if img.ndim != 2:
        raise ValueError("%s: expected a single-channel depth image, got shape %s" % (path, img.shape))
    return img
