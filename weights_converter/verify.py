#!/usr/bin/python3
"""Compare vkpose against the PyTorch reference on one depth frame.

    verify.py CHECKPOINT --depth D.png --camera K.json|fx,fy,cx,cy
              [--depth-scale MM_PER_UNIT] [--seed S] [--config C] [--object NAME]
              [--vkpose build/vkpose] [--rtol 1e-3]
    verify.py --golden DIR [--vkpose build/vkpose]     # compare against DIR/golden.safetensors

Converts the checkpoint, runs the reference (preprocessing with --seed, forward,
post-processing), writes the sampled pixels to choose.bin and runs

    vkpose dump --model M.vkpw --depth D.png --camera fx,fy,cx,cy --choose choose.bin --out dump.safetensors

which must write tensors with the golden names (NOTES.md).  Prints per stage
max-abs and relative error (max|a-b| / max|ref|), then the pose difference
(degrees, millimetres); exits 1 when anything is out of tolerance, 2 on usage
errors (e.g. the vkpose executable is missing).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import vkpw  # noqa: E402

DEFAULT_VKPOSE = os.path.join(os.path.dirname(HERE), "build", "vkpose")


def parse_camera(s):
    if os.path.isfile(s):
        with open(s) as f:
            c = json.load(f)
        return [float(c[k]) for k in ("fx", "fy", "cx", "cy")]
    v = [float(x) for x in s.split(",")]
    if len(v) != 4:
        raise ValueError("--camera needs fx,fy,cx,cy or a JSON file")
    return v


# Discrete decisions (an angle code at a rounding boundary, a KNN near-tie decided by float32
# xyz) can differ between two correct implementations; each such difference changes the rows
# that depend on it downstream. A float stage passes when at most OUTLIER_FRACTION of its
# elements exceed rtol * max|ref|; angle codes may differ by 1 at that fraction of pixels.
OUTLIER_FRACTION = 5e-3


def compare(ref, dump, rtol=1e-3, pose_deg=1.0, pose_mm=2.0, out=print):
    """Returns number of failures. Names missing from the dump count as failures."""
    from reference import postprocess as P
    fails = 0
    out("%-28s %12s %12s  %s" % ("tensor", "max_abs", "rel", "status"))
    for name, r in ref.items():
        if not (name.startswith("pre.") or name.startswith("net.")):
            continue
        if name not in dump:
            out("%-28s %12s %12s  MISSING" % (name, "-", "-"))
            fails += 1
            continue
        d = dump[name]
        if tuple(d.shape) != tuple(r.shape):
            out("%-28s shape %s != reference %s  FAIL" % (name, list(d.shape), list(r.shape)))
            fails += 1
            continue
        if r.dtype.kind in "iu" and _neighbour_level(name) is not None:
            bad, ties = neighbour_mismatches(name, d, r, ref)
            ok = bad == 0
            out("%-28s %12d %12s  %s" % (name, bad, "rows", ("ok (%d rows differ only by equidistant neighbours)" % ties
                                                             if ties else "ok") if ok else "FAIL"))
        elif name == "pre.nrm_angles":
            diff = np.abs(d.astype(np.int64) - r.astype(np.int64))
            bad = int(np.count_nonzero(diff))
            ok = int(diff.max()) <= 1 and bad <= OUTLIER_FRACTION * diff.size
            out("%-28s %12d %12s  %s" % (name, bad, "off by <=1", "ok" if ok else "FAIL"))
        elif r.dtype.kind in "iu":
            bad = int(np.count_nonzero(d.astype(np.int64) != r.astype(np.int64)))
            ok = bad == 0
            out("%-28s %12d %12s  %s" % (name, bad, "mismatches", "ok" if ok else "FAIL"))
        else:
            a, b = d.astype(np.float64), r.astype(np.float64)
            err = np.abs(a - b)
            mx = float(err.max()) if a.size else 0.0
            scale = max(float(np.max(np.abs(b))) if b.size else 0.0, 1e-12)
            rel = mx / scale
            outliers = int(np.count_nonzero(err > rtol * scale))
            ok = bool(np.all(np.isfinite(a))) and outliers <= OUTLIER_FRACTION * a.size
            note = "" if outliers == 0 else " (%d elements, %.3f%%, beyond rtol)" % (outliers, 100.0 * outliers / a.size)
            out("%-28s %12.3e %12.3e  %s%s" % (name, mx, rel, "ok" if ok else "FAIL", note))
        fails += 0 if ok else 1
    if "post.poses" in ref:
        if "post.poses" not in dump or dump["post.poses"].shape != ref["post.poses"].shape:
            out("post.poses missing or of a different shape  FAIL")
            return fails + 1
        for i, (a, b) in enumerate(zip(dump["post.poses"], ref["post.poses"])):
            rd = P.rotation_error_deg(a, b)
            tm = float(np.linalg.norm(a[:, 3].astype(np.float64) - b[:, 3])) * 1000.0
            ok = rd <= pose_deg and tm <= pose_mm
            out("pose %d: %.4f deg, %.3f mm  %s" % (i, rd, tm, "ok" if ok else "FAIL"))
            fails += 0 if ok else 1
    return fails


def _neighbour_level(name):
    for kind in ("nei_idx", "sub_idx", "interp_idx"):
        if name.startswith("pre.cld_" + kind):
            return kind, int(name[len("pre.cld_" + kind):])
    return None


def neighbour_mismatches(name, got, want, ref, tie_m=1e-6):
    """KNN rows must hold the same neighbour sets; a row may differ only where the swapped
    neighbours are within `tie_m` metres of the k-th one's distance (float32 rounding of xyz
    decides such ties). Returns (rows that differ beyond ties, rows that differ only by ties)."""
    # Every level is a prefix of level 0, so level-0 coordinates serve rows and indices alike.
    query = support = ref["pre.cld_xyz0"][0].astype(np.float64)
    bad = ties = 0
    for row, (g, w) in enumerate(zip(got[0], want[0])):
        sg, sw = set(int(v) for v in g), set(int(v) for v in w)
        if sg == sw:
            continue
        dist = lambda j: float(np.sqrt(np.sum((support[j] - query[row]) ** 2)))  # noqa: E731
        kth = max(dist(j) for j in sw)
        if all(abs(dist(j) - kth) <= tie_m for j in sg ^ sw):
            ties += 1
        else:
            bad += 1
    return bad, ties


def run_vkpose(exe, model, depth, camera, choose, outpath):
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        raise FileNotFoundError("vkpose executable not found at %s (build the engine first, or pass --vkpose)" % exe)
    cmd = [exe, "dump", "--model", model, "--depth", depth, "--camera", ",".join("%.9g" % c for c in camera),
           "--choose", choose, "--out", outpath]
    r = subprocess.run(cmd)
    if r.returncode != 0:
        raise RuntimeError("vkpose dump failed (exit %d): %s" % (r.returncode, " ".join(cmd)))
    return vkpw.load(outpath)[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", nargs="?")
    ap.add_argument("--golden", help="directory made by make_golden.py (no reference rerun)")
    ap.add_argument("--depth")
    ap.add_argument("--camera")
    ap.add_argument("--depth-scale", type=float, default=1.0, help="millimetres per depth unit (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--config")
    ap.add_argument("--object")
    ap.add_argument("--vkpose", default=DEFAULT_VKPOSE)
    ap.add_argument("--rtol", type=float, default=1e-3)
    a = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="vkpose_verify_")
    try:
        if a.golden:
            ref, _ = vkpw.load(os.path.join(a.golden, "golden.safetensors"))
            cam = [float(x) for x in ref["input.camera"]]
            dump = run_vkpose(a.vkpose, os.path.join(a.golden, "model.vkpw"), os.path.join(a.golden, "depth.png"),
                              cam, os.path.join(a.golden, "choose.bin"), os.path.join(tmp, "dump.safetensors"))
        else:
            if not (a.checkpoint and a.depth and a.camera):
                ap.error("CHECKPOINT, --depth and --camera are required (or --golden DIR)")
            if not (os.path.isfile(a.vkpose) and os.access(a.vkpose, os.X_OK)):
                raise FileNotFoundError("vkpose executable not found at %s (build the engine first, or pass --vkpose)"
                                        % a.vkpose)
            import torch
            import convert
            from reference import model as M, pipeline, render as R
            cam = parse_camera(a.camera)
            mpath = os.path.join(tmp, "model.vkpw")
            meta = convert.convert(a.checkpoint, mpath, a.config, a.object)
            cfg = json.loads(meta["vkpose.config"])
            raw = R.load_png_u16(a.depth).astype(np.float64)
            unit_mm = cfg["depth_to_m"] * 1000.0                # model's raw unit in mm
            depth = np.clip(np.round(raw * a.depth_scale / unit_mm), 0, 65535).astype(np.uint16)
            dpath = os.path.join(tmp, "depth.png")
            R.save_png_u16(dpath, depth)
            sd, _ = convert.load_checkpoint(a.checkpoint)
            model = M.SwinDePose(cfg)
            model.load_state_dict(sd)
            ref, pre, _ = pipeline.run(model, cfg, depth, cam, a.seed, json.loads(meta["vkpose.objects"]))
            cpath = os.path.join(tmp, "choose.bin")
            pre["choose"][0, 0].astype("<i4").tofile(cpath)
            dump = run_vkpose(a.vkpose, mpath, dpath, cam, cpath, os.path.join(tmp, "dump.safetensors"))
        fails = compare(ref, dump, a.rtol)
    except FileNotFoundError as e:
        print("verify.py: error: %s" % e, file=sys.stderr)
        return 2
    except Exception as e:  # conversion / engine errors: one clear line
        print("verify.py: error: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        return 2
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("FAILED: %d stage(s) out of tolerance" % fails if fails else "all stages within tolerance")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
