"""Reference pre-processing (official swin_de_pose/datasets/linemod/linemod_dataset.py Dataset.get_item), numpy + OpenCV, seeded.

depth (uint16) -> ip_basic multiscale fill -> normalSpeed normals -> angle image
(per-image min-max) -> back-projection -> sampling (wrap padding) -> shuffle ->
9-channel point features -> 4-level KNN / sub / interp indices.

All randomness comes from one numpy RandomState(seed) used exactly like the
official loader uses the global numpy RNG (shuffle of the selection mask, then
shuffle of the order), so a frame replays exactly for a given seed.
"""
import numpy as np
import cv2

FULL_KERNEL_5 = np.ones((5, 5), np.uint8)
FULL_KERNEL_9 = np.ones((9, 9), np.uint8)


def _cross(n):
    k = np.zeros((n, n), np.uint8)
    k[n // 2, :] = 1
    k[:, n // 2] = 1
    return k


CROSS_KERNEL_3, CROSS_KERNEL_5, CROSS_KERNEL_7 = _cross(3), _cross(5), _cross(7)


# --------------------------------------------------------------------------- ip_basic (swin_de_pose/utils/ip_basic/ip_basic/depth_map_utils_ycb.py)

def _top_mask(img):
    """top_mask[r,c] = r >= first row with img>0.01 (argmax semantics: 0 if none)."""
    top = np.argmax(img > 0.01, axis=0)
    rows = np.arange(img.shape[0])[:, None]
    return rows >= top[None, :]


def fill_in_multiscale(depth_m, max_depth=3.0):
    """ip_basic fill_in_multiscale (2nd definition in depth_map_utils_ycb.py),
    extrapolate=False, blur_type='bilateral'. float32 metres in and out."""
    d = np.float32(depth_m)
    near = (d > 0.01) & (d <= 1.0)
    med = (d > 1.0) & (d <= 2.0)
    far = d > 2.0
    s1 = d.copy()
    v = s1 > 0.01
    s1[v] = max_depth - s1[v]
    dfar = cv2.dilate(np.multiply(s1, far), CROSS_KERNEL_3)
    dmed = cv2.dilate(np.multiply(s1, med), CROSS_KERNEL_5)
    dnear = cv2.dilate(np.multiply(s1, near), CROSS_KERNEL_7)
    s2 = s1.copy()
    s2[dfar > 0.01] = dfar[dfar > 0.01]
    s2[dmed > 0.01] = dmed[dmed > 0.01]
    s2[dnear > 0.01] = dnear[dnear > 0.01]
    s3 = cv2.morphologyEx(s2, cv2.MORPH_CLOSE, FULL_KERNEL_5)
    s4 = s3.copy()
    blurred = cv2.medianBlur(s3, 5)
    v = s3 > 0.01
    s4[v] = blurred[v]
    top = _top_mask(s4)
    empty = ~(s4 > 0.01) & top
    dil = cv2.dilate(s4, FULL_KERNEL_9)
    s5 = s4.copy()
    s5[empty] = dil[empty]
    top = _top_mask(s5)
    s7 = s5.copy()
    for _ in range(6):
        empty = (s7 < 0.01) & top
        dil = cv2.dilate(s7, FULL_KERNEL_5)
        s7[empty] = dil[empty]
    blurred = cv2.medianBlur(s7, 5)
    v = (s7 > 0.01) & top
    s7[v] = blurred[v]
    blurred = cv2.bilateralFilter(s7, 5, 0.5, 2.0)
    s7[v] = blurred[v]
    out = s7.copy()
    v = out > 0.01
    out[v] = max_depth - out[v]
    return out


def fill_missing(depth_raw, cam_scale, max_depth=3.0):
    """Basic_Utils.fill_missing(dpt, cam_scale, 1): float32 result in raw units."""
    return fill_in_multiscale(depth_raw / cam_scale, max_depth) * cam_scale


# --------------------------------------------------------------------------- normalSpeed (github.com/hfutcgncas/normalSpeed depth_normal)

def depth_normal(depth_u16, fx, fy, k=5, dist_thr=2000, diff_thr=20):
    """normalSpeed.depth_normal(depth_mm_u16, fx, fy, k, dist, diff, False) -> HxWx3 f32."""
    dep = np.asarray(depth_u16).astype(np.int64)
    H, W = dep.shape
    out = np.zeros((3, H, W), np.float32)
    y0, y1, x0, x1 = k, H - k - 1, k, W - k - 1
    if y1 > y0 and x1 > x0:
        d = dep[y0:y1, x0:x1]
        A00 = np.zeros_like(d); A01 = np.zeros_like(d); A11 = np.zeros_like(d)
        b0 = np.zeros_like(d); b1 = np.zeros_like(d)
        for (i, j) in ((-k, -k), (0, -k), (k, -k), (-k, 0), (k, 0), (-k, k), (0, k), (k, k)):
            delta = dep[y0 + j:y1 + j, x0 + i:x1 + i] - d
            f = (np.abs(delta) < diff_thr).astype(np.int64)
            A00 += f * i * i; A01 += f * i * j; A11 += f * j * j
            b0 += f * i * delta; b1 += f * j * delta
        det = A00 * A11 - A01 * A01
        ddx = A11 * b0 - A01 * b1
        ddy = -A01 * b0 + A00 * b1
        nx = np.float32(fx) * ddx.astype(np.float32)
        ny = np.float32(fy) * ddy.astype(np.float32)
        nz = (-det * d).astype(np.float32)
        s = np.sqrt(nx * nx + ny * ny + nz * nz)
        ok = (s > 0) & (d < dist_thr)
        inv = np.where(ok, np.float32(1.0) / np.where(ok, s, np.float32(1)), np.float32(0))
        out[0, y0:y1, x0:x1] = np.where(ok, nx * inv, 0)
        out[1, y0:y1, x0:x1] = np.where(ok, ny * inv, 0)
        out[2, y0:y1, x0:x1] = np.where(ok, nz * inv, 0)
    for c in range(3):
        out[c] = cv2.medianBlur(out[c], 3)
    return np.ascontiguousarray(out.transpose(1, 2, 0))


# --------------------------------------------------------------------------- angles (create_angle_npy.py pseudo_nrm_angle, linemod_dataset.py Dataset.scale_pseudo)

def pseudo_nrm_angle(nrm):
    """create_angle_npy.py::pseudo_nrm_angle (float32). HxWx3 degrees, 360 = invalid."""
    nrm = np.asarray(nrm, np.float32)
    invalid = np.sum(nrm, axis=-1, dtype=np.float32) == 0
    v = nrm + invalid[..., None].astype(np.float32)
    eps = np.float32(1e-6)
    v = np.where(v > np.float32(1.0) - eps, np.float32(1.0), v)
    v = np.where(v < eps - np.float32(1.0), np.float32(-1.0), v)
    a = (np.arccos(v).astype(np.float32) * np.float32(180.0)) / np.float32(np.pi)
    return (a + np.where(invalid, np.float32(360), np.float32(0))[..., None]).astype(np.float32)


def scale_pseudo(angles):
    """linemod_dataset.py::scale_pseudo + np.uint8 -> HxWx3 uint8 (255 = invalid)."""
    a = np.array(angles, np.float32, copy=True)
    for k in range(3):
        ch = a[:, :, k]
        ch[ch == 360] = 255
        V = ch < 255
        if V.any():
            lo, hi = ch[V].min(), ch[V].max()
            with np.errstate(divide="ignore", invalid="ignore"):      # hi == lo: unguarded in the official code
                factor = np.float64(254) / np.float64(np.float32(hi - lo))   # numpy-1.x float64 scalar
                ch[V] = (ch[V] - lo) * np.float32(factor)               # float32 array math
    with np.errstate(invalid="ignore"):
        return a.astype(np.uint8)


# --------------------------------------------------------------------------- points (linemod_dataset.py Dataset.dpt_2_pcld, Dataset.get_item)

def dpt_2_pcld(dpt_m, K):
    """float64 back-projection (official dpt_2_pcld), zero where z <= 1e-8."""
    H, W = dpt_m.shape
    dpt = dpt_m.astype(np.float32)
    msk = (dpt > 1e-8).astype(np.float32)
    cols = np.arange(W)[None, :].repeat(H, 0)   # official 'ymap'
    rows = np.arange(H)[:, None].repeat(W, 1)   # official 'xmap'
    x = (cols - K[0][2]) * dpt / K[0][0]
    y = (rows - K[1][2]) * dpt / K[1][1]
    xyz = np.concatenate((x[..., None], y[..., None], dpt[..., None].astype(np.float64)), axis=2) * msk[:, :, None]
    xyz[np.isnan(xyz)] = 0.0
    xyz[np.isinf(xyz)] = 0.0
    return xyz


def sample_points(valid_flat, n, rng):
    """Official selection: random subset (mask shuffle) or wrap padding, then shuffle."""
    choose = valid_flat.nonzero()[0].astype(np.uint32)
    if len(choose) < 400:
        raise ValueError("frame rejected: only %d valid pixels (< 400)" % len(choose))
    c2 = np.arange(len(choose))
    if len(c2) > n:
        c_mask = np.zeros(len(c2), dtype=int)
        c_mask[:n] = 1
        rng.shuffle(c_mask)
        c2 = c2[c_mask.nonzero()]
    else:
        c2 = np.pad(c2, (0, n - len(c2)), "wrap")
    choose = choose[c2]
    sf = np.arange(choose.shape[0])
    rng.shuffle(sf)
    return choose[sf].astype(np.int64)


def knn_distances(support, query):
    """The canonical KNN metric (the engine's shaders compute exactly this): float32 coordinates,
    d = (dx*dx + dy*dy) + dz*dz with dx = q_x - s_x, every operation float32 rounded to nearest
    (no fused multiply-add). [len(query), len(support)] float32."""
    s = np.asarray(support, np.float32)
    q = np.asarray(query, np.float32)
    d = np.square(q[:, None, 0] - s[None, :, 0])
    d += np.square(q[:, None, 1] - s[None, :, 1])
    d += np.square(q[:, None, 2] - s[None, :, 2])
    return d


def knn(support, query, k, chunk=256):
    """Exact KNN under knn_distances, ties broken by the lower support index: the k smallest
    (distance, index) pairs in lexicographic order. Returns int64 [len(query), k]. (The official
    code uses a nanoflann KD-tree, whose choice among exactly equidistant points depends on its
    traversal order, not on anything the network learnt.)"""
    n = np.asarray(support).shape[0]
    if k > n:
        raise ValueError("knn: k=%d > %d support points" % (k, n))
    out = np.empty((np.asarray(query).shape[0], k), np.int64)
    for b in range(0, out.shape[0], chunk):
        d = knn_distances(support, np.asarray(query)[b:b + chunk])
        if k < n:
            cand = np.argpartition(d, k - 1, axis=1)[:, :k]
            kth = np.take_along_axis(d, cand, 1).max(1)
        else:
            cand = np.broadcast_to(np.arange(n), d.shape)
            kth = None
        cd = np.take_along_axis(d, cand, 1)
        order = np.lexsort((cand, cd), axis=1)
        res = np.take_along_axis(cand, order, 1)
        if kth is not None:
            # argpartition picks arbitrarily among points tied with the k-th distance: such rows
            # take the lowest indices at that distance.
            amb = np.count_nonzero(d <= kth[:, None], axis=1) > k
            for r in np.nonzero(amb)[0]:
                res[r] = np.lexsort((np.arange(n), d[r]))[:k]
        out[b:b + chunk] = res
    return out


def multilevel_indices(cld, k=16, ratios=(4, 4, 4, 4)):
    """4-level nei / sub / interp indices (official get_item loop), int64."""
    res = {}
    for i, r in enumerate(ratios):
        nei = knn(cld, cld, k)
        sub = cld[:cld.shape[0] // r, :]
        res["cld_xyz%d" % i] = cld.astype(np.float32).copy()
        res["cld_nei_idx%d" % i] = nei
        res["cld_sub_idx%d" % i] = nei[:cld.shape[0] // r, :].copy()
        res["cld_interp_idx%d" % i] = knn(sub, cld, 1)
        cld = sub
    return res


def preprocess(depth_raw, K, cfg, seed, choose=None, color=None):
    """Full reference pre-processing of one frame.

    depth_raw: HxW uint16 in the dataset's raw unit (LM: mm; YCB: 1/10000 m).
    K: 3x3 (or fx,fy,cx,cy). color: HxWx3 uint8 RGB, required when cfg["image_modality"]
    is "rgb" (the released YCB loader: the colour image replaces the angle image as the Swin
    input and in point channels 3..5). Returns a dict of numpy arrays (batch dim added to the
    network inputs, like the official DataLoader)."""
    K = np.asarray(K, np.float64)
    if K.shape == (4,):
        K = np.array([[K[0], 0, K[2]], [0, K[1], K[3]], [0, 0, 1]], np.float64)
    depth_raw = np.asarray(depth_raw)
    H, W = depth_raw.shape
    if (H, W) != (cfg["img_h"], cfg["img_w"]):
        raise ValueError("depth is %dx%d, config %s expects %dx%d" % (H, W, cfg["name"], cfg["img_h"], cfg["img_w"]))
    maxd = cfg["fill_max_depth"]
    if cfg["dataset"] == "ycb":
        cam_scale = np.float32(round(1.0 / cfg["depth_to_m"]))
        filled_f = fill_missing(depth_raw, cam_scale, maxd)            # float32, raw units
        valid = filled_f > 1e-6
        dpt_mm = (filled_f.copy() / 10).astype(np.uint16)
        dpt_m = filled_f.astype(np.float32) / cam_scale
        filled_out = filled_f
    else:
        cam_scale = 1000.0
        filled_f = fill_missing(depth_raw, cam_scale, maxd)
        dpt_mm = filled_f.copy().astype(np.uint16)
        valid = dpt_mm > 1e-6
        dpt_m = dpt_mm.astype(np.float32) / cam_scale
        filled_out = dpt_mm
    nrm = depth_normal(dpt_mm, K[0][0], K[1][1], cfg["normal_kernel"], cfg["normal_dist_thr"], cfg["normal_diff_thr"])
    angles = pseudo_nrm_angle(nrm)
    nrm_angles = scale_pseudo(angles)                                   # HxWx3 uint8
    if cfg["image_modality"] == "rgb":
        color = np.asarray(color) if color is not None else None
        if color is None or color.shape != (H, W, 3) or color.dtype != np.uint8:
            raise ValueError("config %s sees the colour image: an %dx%dx3 uint8 RGB image is required"
                             % (cfg["name"], H, W))
        nrm_angles = color                                              # ycb_dataset.py get_item
    xyz = dpt_2_pcld(dpt_m, K)
    rng = np.random.RandomState(seed)
    if choose is None:
        choose = sample_points(valid.flatten(), cfg["n_points"], rng)
    choose = np.asarray(choose, np.int64)
    cld = xyz.reshape(-1, 3)[choose, :]
    ang_pt = nrm_angles.reshape(-1, 3)[choose, :].astype(np.float32)
    nrm_pt = nrm.reshape(-1, 3)[choose, :]
    cld_angle_nrm = np.concatenate((cld, ang_pt, nrm_pt), axis=1).transpose(1, 0).astype(np.float32)
    lv = multilevel_indices(cld.astype(np.float32), cfg["randla_k"], cfg["randla_sub_ratio"])
    out = {
        "depth_raw": depth_raw,
        "camera": np.array([K[0][0], K[1][1], K[0][2], K[1][2]], np.float64),
        "depth_filled": filled_out,
        "normals": nrm,
        "angles_deg": angles,
        "nrm_angles_u8": nrm_angles,
        "nrm_angles": nrm_angles.transpose(2, 0, 1)[None].astype(np.float32),
        "choose": choose[None, None, :],
        "cld_angle_nrm": cld_angle_nrm[None],
    }
    for k_, v in lv.items():
        out[k_] = v[None]
    return out


NET_INPUT_KEYS = ["nrm_angles", "cld_angle_nrm", "choose"] + [
    "cld_%s%d" % (n, i) for i in range(4) for n in ("xyz", "nei_idx", "sub_idx", "interp_idx")]


def to_torch_inputs(pre):
    import torch
    d = {}
    for k in NET_INPUT_KEYS:
        a = pre[k]
        d[k] = torch.from_numpy(np.ascontiguousarray(a)).long() if a.dtype.kind in "iu" else \
            torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))
    return d
