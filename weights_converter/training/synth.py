"""Random depth scenes for training and held-out testing (weights_converter/README.md, "Training").

One scene = the target LM-O mesh resting on a floor plane at a random yaw (small tilt), seen by
a camera 0.6-1.3 m away looking down obliquely, with 2-5 distractor meshes of the other LM-O
objects around it (one of them often between the camera and the target), rendered with the
reference z-buffer (reference/render.py) and passed through a sensor model: depth noise that
grows with distance, missing depth at depth edges, random drop-outs and holes, and no depth
beyond a random far limit.

The camera is a `width`x`height` window of the LineMod camera (its focal length; the principal
point of a random window of the 640x480 frame), so the network learns every viewing direction of
the full frame; at 640x480 the window is the whole frame (no offset), the target's projected
centre uniform over the image with a margin that keeps most of it in view. Everything is a
function of (seed, index, stream): `scene(seed, i, stream)` draws the same scene every time, and
the three streams (TRAIN, TEST, VALIDATION) never share a draw. `scene(..., negative=True)` is
another draw of the same generator with the target removed (its distractors, occluder, floor and
sensor effects kept).

A frame is `sensor_model(clean_render(scene))`: the noiseless z-buffer and label map, then the
sensor effects from the generator that drew the scene. Training reuses a frame's clean render and
redraws only its sensor effects, from `sensor_rng(seed, i, stream, epoch)`.
"""
import numpy as np

from weights_converter.reference import render as R

LINEMOD_K = (572.4114, 573.57043, 325.2611, 242.04899)
FULL_W, FULL_H = 640, 480
TRAIN, TEST, VALIDATION = 0, 1, 2       # seed streams
_NEGATIVE, _RESENSOR = 1, 2             # extra seed words: a scene without its target, a sensor redraw


def _rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _align(a, b):
    """Smallest rotation taking unit vector a to unit vector b."""
    v, c = np.cross(a, b), float(a @ b)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _mesh(obj_id):
    return R.load_ply(R.data_path("lmo", "models", "obj_%06d.ply" % obj_id))[0]


def _rest(rng, obj_id, max_tilt_deg):
    """World (z up, floor z = 0) rotation and position of an object resting on the floor."""
    tilt = np.radians(max_tilt_deg)
    Rw = _rot(2, rng.uniform(0, 2 * np.pi)) @ _rot(0, rng.uniform(-tilt, tilt)) @ _rot(1, rng.uniform(-tilt, tilt))
    v = _mesh(obj_id) @ Rw.T
    return Rw, -v[:, 2].min(), np.linalg.norm(v[:, :2], axis=1).max()


def _camera(rng, width, height):
    """A random width x height window of the LineMod frame: (fx, fy, cx, cy)."""
    fx, fy, cx, cy = LINEMOD_K
    ox, oy = rng.randint(0, FULL_W - width + 1), rng.randint(0, FULL_H - height + 1)
    return (fx, fy, cx - ox, cy - oy)


def sample_scene(rng, target_id, width, height, n_distractors=(2, 5)):
    """Random poses: {K, objects: [{obj_id, R, t_mm}] (target first), floor (n, c) in camera mm}."""
    K = _camera(rng, width, height)
    Rt, zt, rt = _rest(rng, target_id, 12)
    p_t = np.array([0.0, 0.0, zt])
    dist = rng.uniform(600, 1300)
    el, az = np.radians(rng.uniform(20, 70)), rng.uniform(0, 2 * np.pi)
    cam = p_t + dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    z = (p_t - cam) / np.linalg.norm(p_t - cam)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    R0 = np.stack([x, np.cross(z, x), z])                 # world -> camera looking at the target
    margin = 0.35 * rt * K[0] / dist                       # keep most of the target in the window
    u = rng.uniform(min(margin, width / 2), max(width - margin, width / 2))
    v = rng.uniform(min(margin, height / 2), max(height - margin, height / 2))
    ray = np.array([(u - K[2]) / K[0], (v - K[3]) / K[1], 1.0])
    Rcw = _align(np.array([0, 0, 1.0]), ray / np.linalg.norm(ray)) @ _rot(2, np.radians(rng.uniform(-10, 10))) @ R0
    objs = [{"obj_id": target_id, "R": Rcw @ Rt, "t_mm": Rcw @ (p_t - cam)}]
    others = [i for i in R.LMO_IDS if i != target_id]
    placed = [(p_t[:2], rt)]
    for k in range(rng.randint(n_distractors[0], n_distractors[1] + 1)):
        oid = others[rng.randint(len(others))]
        Rd, zd, rd = _rest(rng, oid, 12)
        for _ in range(20):
            # the first distractor often stands right between the camera and the target
            front = k == 0 and rng.rand() < 0.6
            a = az + rng.uniform(-0.35, 0.35) if front else rng.uniform(0, 2 * np.pi)
            xy = p_t[:2] + rng.uniform(rt + rd, rt + rd + (60 if front else 250)) * np.array([np.cos(a), np.sin(a)])
            if all(np.linalg.norm(xy - q) > r + rd for q, r in placed):
                placed.append((xy, rd))
                objs.append({"obj_id": oid, "R": Rcw @ Rd, "t_mm": Rcw @ (np.array([xy[0], xy[1], zd]) - cam)})
                break
    n = Rcw @ np.array([0, 0, 1.0])
    return {"K": K, "objects": objs, "floor": (n, float(n @ (-Rcw @ cam)))}


def clean_render(scene, width, height):
    """Noiseless depth (float64 mm, 0 = no surface) of the meshes and the floor, and the per-pixel
    LM object id (int32, 0 = floor / none)."""
    K = scene["K"]
    depth, label, _ = R.render_scene(K, height, width, scene["objects"], floor=False, dropout=0.0)
    z = depth.astype(np.float64)
    z[depth == 0] = np.inf
    n, c = scene["floor"]
    vv, uu = np.mgrid[0:height, 0:width]
    den = ((uu - K[2]) / K[0]) * n[0] + ((vv - K[3]) / K[1]) * n[1] + n[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        zf = np.where(np.abs(den) > 1e-9, c / den, np.inf)
    zf[zf <= 0] = np.inf
    floor = zf < z
    label[floor] = 0
    z = np.where(floor, zf, z)
    z[~np.isfinite(z)] = 0
    return z, label


def sensor_model(clean, rng):
    """Depth (uint16 mm) as the sensor sees the noiseless depth `clean` (mm, 0 = no surface): noise
    growing with distance, drop-outs at depth edges and at random, holes, a far limit."""
    height, width = clean.shape
    ok = clean > 0
    z = clean.astype(np.float64)
    zm = z / 1000.0
    z = z + rng.randn(height, width) * (0.6 + 1.2 * zm * zm) * rng.uniform(0.5, 1.5)
    gy, gx = np.abs(np.diff(z, axis=0, prepend=z[:1])), np.abs(np.diff(z, axis=1, prepend=z[:, :1]))
    edge = np.maximum(gx, gy) > 12
    drop = (edge & (rng.rand(height, width) < 0.6)) | (rng.rand(height, width) < rng.uniform(0, 0.04))
    drop |= z > rng.uniform(1400, 2600)                     # no return beyond the far limit
    for _ in range(rng.randint(0, 9)):
        hh, ww = rng.randint(2, 10), rng.randint(2, 10)
        r0, c0 = rng.randint(0, height - hh), rng.randint(0, width - ww)
        drop[r0:r0 + hh, c0:c0 + ww] = True
    z[drop | ~ok] = 0
    return np.clip(np.round(z), 0, 65535).astype(np.uint16)


def draw(seed, index, stream, target_id, width, height, negative=False):
    """The (seed, index, stream) scene dict (without its target when `negative`) and the generator
    that drew it, positioned at the scene's sensor draw."""
    rng = np.random.RandomState([seed, index, stream, _NEGATIVE] if negative else [seed, index, stream])
    s = sample_scene(rng, target_id, width, height)
    if negative:
        s["objects"] = s["objects"][1:]
    return s, rng


def sensor_rng(seed, index, stream, epoch):
    """The generator of the sensor effects of a scene's `epoch`-th training use (no scene shares it)."""
    return np.random.RandomState([seed, index, stream, _RESENSOR, epoch])


def scene(seed, index, stream, target_id, width, height, negative=False):
    """The (seed, index, stream) frame: (depth uint16 mm, label map, scene dict)."""
    s, rng = draw(seed, index, stream, target_id, width, height, negative)
    clean, label = clean_render(s, width, height)
    return sensor_model(clean, rng), label, s
