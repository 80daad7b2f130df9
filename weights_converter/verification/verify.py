#!/usr/bin/python3
"""Compare vkpose against the PyTorch reference on one depth frame.

    verify.py CHECKPOINT --depth D.png --camera K.json|fx,fy,cx,cy
              [--depth-scale MM_PER_UNIT] [--seed S] [--config C] [--object NAME]
              [--input angles|rgb] [--color C.png] [--vkpose build/vkpose] [--rtol 1e-3]
              [--precision fp32|fp16]
    verify.py --golden DIR [--vkpose build/vkpose] [--precision fp32|fp16]   # against DIR/golden.safetensors

Converts the checkpoint, runs the reference (preprocessing with --seed, forward,
post-processing), writes the sampled pixels to choose.bin, the reference's point-level indices
to indices.safetensors and its normal-angle image to angles.safetensors, and runs

    vkpose dump --model M.vkpw --depth D.png --camera fx,fy,cx,cy [--color C.png]
                --choose choose.bin --indices indices.safetensors [--angles angles.safetensors]
                --out dump.safetensors

which must write tensors with the golden names (../README.md). The preprocessing is compared as
the engine computes it (its own KNN included: the indices must be identical, ties are broken
canonically in both); the network runs on the replayed indices and angle image (angle models),
so that its stages are compared on identical inputs: a neighbour choice or an angle code
cannot hide or fake a network error. Prints per stage max-abs and relative error
(max|a-b| / max|ref|), the preprocessing's angle-code differences on a line of their own,
then the pose difference (degrees, millimetres); exits 1 when anything is out of tolerance, 2
on usage errors (e.g. the vkpose executable is missing).

Tolerance rule: a float stage passes when every element is within rtol * max|ref|. The only
discrete difference two correct implementations may show is an angle code off by one (a
float32 quotient at a truncation boundary, pre.nrm_angles): at most OUTLIER_FRACTION of the
codes, reported as preprocessing parity. The engine's own point cloud (pre.cld_angle_nrm)
carries those codes, so it may hold as many elements beyond rtol, none beyond
OUTLIER_BOUND * rtol * max|ref|; the network stages and the poses, computed from the
reference's codes, get no such allowance.

--precision fp16 (vkpose stores the network's activations and weights as fp16): the
preprocessing stays fp32 and keeps its tolerances; each network stage's tolerance becomes
FP16_FACTOR times the error of the reference itself run with fp16 storage emulated
(reference/storage_rounding.py: PyTorch's own fp16 conversion of every weight and module
output), against the fp32 reference (never below --rtol). The same emulation in bfloat16 (8
mantissa bits instead of 11: a conversion that loses bits) must fail every network stage, or
the tolerances could not catch a wrong half conversion and the run fails. FP16_FACTOR = 4: on
the tiny and LineMod golden sets vkpose's fp16 errors are 0.7-3.0x the emulation's (vkpose
stores fewer intermediates, fused in its kernels, and some others, e.g. attentive-pooling
scores) and the bfloat16 emulation's are 5.3-42x. Poses keep the fp32 pose tolerance.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter import REPO, vkpw  # noqa: E402

DEFAULT_VKPOSE = os.path.join(REPO, "build", "vkpose")


def parse_camera(s):
    if os.path.isfile(s):
        with open(s) as f:
            c = json.load(f)
        return [float(c[k]) for k in ("fx", "fy", "cx", "cy")]
    v = [float(x) for x in s.split(",")]
    if len(v) != 4:
        raise ValueError("--camera needs fx,fy,cx,cy or a JSON file")
    return v


OUTLIER_FRACTION = 5e-3
OUTLIER_BOUND = 30.0
ANGLES = "pre.nrm_angles"
FP16_FACTOR = 4.0
INDEX_NAMES = ("nei_idx", "sub_idx", "interp_idx")


def relative_errors(ref, got):
    """max|got - ref| / max|ref| per float network stage."""
    out = {}
    for name, r in ref.items():
        if name.startswith("net.") and r.dtype.kind == "f" and name in got:
            b = r.astype(np.float64)
            out[name] = float(np.max(np.abs(got[name].astype(np.float64) - b))) / max(float(np.max(np.abs(b))), 1e-12)
    return out


def fp16_tolerances(model, cfg, depth, cam, seed, objects, choose, rtol, color=None, out=print):
    """Per-stage fp16 tolerances from the emulated fp16 reference, and the number of network
    stages the bfloat16 emulation passes under them (0 when they would catch it)."""
    import torch
    from weights_converter.reference import pipeline
    from weights_converter.reference.storage_rounding import rounded_storage
    base, _, _ = pipeline.run(model, cfg, depth, cam, seed, objects, choose=choose, color=color)
    errors = {}
    for dtype in (torch.float16, torch.bfloat16):
        with rounded_storage(model, dtype):
            emulated, _, _ = pipeline.run(model, cfg, depth, cam, seed, objects, choose=choose, color=color)
        errors[dtype] = relative_errors(base, emulated)
    tol = {n: max(rtol, FP16_FACTOR * e) for n, e in errors[torch.float16].items()}
    passing = [n for n, e in errors[torch.bfloat16].items() if e <= tol[n]]
    out("fp16 tolerances: %g x the emulated fp16 reference's error per stage (%.2e to %.2e); the bfloat16 "
        "emulation's errors are %.1f-%.1fx those tolerances: %s" % (
            FP16_FACTOR, min(tol.values()), max(tol.values()),
            min(errors[torch.bfloat16][n] / tol[n] for n in tol), max(errors[torch.bfloat16][n] / tol[n] for n in tol),
            "caught at every network stage" if not passing else "NOT caught at %s" % ", ".join(passing)))
    return tol, len(passing)


def compare(ref, dump, rtol=1e-3, pose_deg=1.0, pose_mm=2.0, out=print, stage_rtol=None):
    """Returns number of failures. Names missing from the dump count as failures. stage_rtol:
    per-stage tolerances replacing rtol (fp16)."""
    stage_rtol = stage_rtol or {}
    from weights_converter.reference import postprocess as P
    fails = 0
    codes_differ = 0  # angle codes off by one: the discrete difference the engine's point cloud inherits
    code_diff_max = 0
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
            out("%-28s %12d %12s  %s" % (name, bad, "rows", "ok" if ok else
                                         "FAIL (%d of them exact ties under the canonical metric: tie-break differs)"
                                         % ties if ties else "FAIL"))
        elif name == ANGLES:
            diff = np.abs(d.astype(np.int64) - r.astype(np.int64))
            bad = int(np.count_nonzero(diff))
            ok = int(diff.max()) <= 1 and bad <= OUTLIER_FRACTION * diff.size
            codes_differ, code_diff_max = bad, int(diff.max())
            out("%-28s %12d %12s  %s" % (name, bad, "off by <=1", ("ok (discrete differences, reported)" if bad else "ok")
                                         if ok else "FAIL"))
        elif r.dtype.kind in "iu":
            bad = int(np.count_nonzero(d.astype(np.int64) != r.astype(np.int64)))
            ok = bad == 0
            out("%-28s %12d %12s  %s" % (name, bad, "mismatches", "ok" if ok else "FAIL"))
        else:
            tol = stage_rtol.get(name, rtol)
            a, b = d.astype(np.float64), r.astype(np.float64)
            err = np.abs(a - b)
            mx = float(err.max()) if a.size else 0.0
            scale = max(float(np.max(np.abs(b))) if b.size else 0.0, 1e-12)
            rel = mx / scale
            outliers = int(np.count_nonzero(err > tol * scale))
            # Only an angle-code difference the engine's own cloud inherits may explain elements
            # beyond rtol, and within bounds; the network ran on the reference's codes.
            inherits = bool(codes_differ) and name.startswith("pre.")
            allowed = int(OUTLIER_FRACTION * a.size) if inherits else 0
            ok = bool(np.all(np.isfinite(a))) and outliers <= allowed and rel <= (OUTLIER_BOUND * tol if inherits else tol)
            note = "" if outliers == 0 else " (%d elements, %.3f%%, beyond rtol%s)" % (
                outliers, 100.0 * outliers / a.size, ", from the angle codes" if inherits else "")
            out("%-28s %12.3e %12.3e  %s%s%s" % (name, mx, rel, "ok" if ok else "FAIL", note,
                                                 "" if name not in stage_rtol else " (tolerance %.2e)" % tol))
        fails += 0 if ok else 1
    if ANGLES in ref and ANGLES in dump and dump[ANGLES].shape == ref[ANGLES].shape:
        out("preprocessing: %d of %d angle codes differ%s (preprocessing parity; the network ran on the reference's)"
            % (codes_differ, ref[ANGLES].size, ", by at most %d" % code_diff_max if codes_differ else ""))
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
    for kind in INDEX_NAMES:
        if name.startswith("pre.cld_" + kind):
            return kind, int(name[len("pre.cld_" + kind):])
    return None


def neighbour_mismatches(name, got, want, ref):
    """Rows of an index tensor that differ from the reference's. Both sides break ties the same
    canonical way, so any differing row is a failure; returns (differing rows, how many of them
    differ only among points at exactly the same canonical distance, i.e. in the tie-break)."""
    from weights_converter.reference import preprocess as PP
    kind, level = _neighbour_level(name)
    pts = ref["pre.cld_xyz%d" % level][0]
    query, support = pts[:got.shape[1]], pts  # sub_idx: the first rows of nei_idx
    if kind == "interp_idx":  # the next level (a prefix) is the support
        support = pts[:ref["pre.cld_sub_idx%d" % level].shape[1]]
    rows = np.nonzero(np.any(got[0] != want[0], axis=1))[0]
    ties = 0
    for row in rows:
        d = PP.knn_distances(support, query[row:row + 1])[0]
        g, w = got[0][row], want[0][row]
        if np.array_equal(np.sort(d[g]), np.sort(d[w])):
            ties += 1
    return len(rows), ties


def write_indices(ref, path):
    """The reference's point-level indices as int32, for vkpose dump --indices."""
    names = [n for n in ref if _neighbour_level(n) is not None]
    vkpw.save(path, {n: np.ascontiguousarray(ref[n], np.int32) for n in names}, {"vkpose.indices": "1"})


def write_angles(ref, cfg, path):
    """The reference's normal-angle image, for vkpose dump --angles: returns `path`, or None for
    a model that sees the colour image instead (its pre.nrm_angles holds the colour image)."""
    if cfg["image_modality"] == "rgb":
        return None
    vkpw.save(path, {ANGLES: np.ascontiguousarray(ref[ANGLES], np.uint8)}, {"vkpose.angles": "1"})
    return path


def run_vkpose(exe, model, depth, camera, choose, indices, outpath, color=None, precision="fp32", angles=None):
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        raise FileNotFoundError("vkpose executable not found at %s (build the engine first, or pass --vkpose)" % exe)
    cmd = [exe, "dump", "--model", model, "--depth", depth, "--camera", ",".join("%.17g" % c for c in camera),
           "--choose", choose, "--indices", indices, "--out", outpath, "--precision", precision] + (
               ["--color", color] if color else []) + (["--angles", angles] if angles else [])
    r = subprocess.run(cmd)
    if r.returncode != 0:
        raise RuntimeError("vkpose dump failed (exit %d): %s" % (r.returncode, " ".join(cmd)))
    return vkpw.load(outpath)[0]


def golden_fp16_tolerances(golden, camera, rtol):
    """fp16_tolerances() for a make_golden.py directory (its checkpoint, frame and point selection)."""
    from weights_converter import checkpoint
    from weights_converter.reference import render as R
    _, meta = vkpw.load(os.path.join(golden, "model.vkpw"))
    model, cfg = checkpoint.load_model(os.path.join(golden, "model.pth.tar"), json.loads(meta["vkpose.config"]))
    color = None
    if cfg["image_modality"] == "rgb":
        import cv2
        color = np.ascontiguousarray(cv2.imread(os.path.join(golden, "color.png"), cv2.IMREAD_COLOR)[:, :, ::-1])
    choose = np.fromfile(os.path.join(golden, "choose.bin"), "<i4")
    cam = [float(camera[n]) for n in ("fx", "fy", "cx", "cy")]
    return fp16_tolerances(model, cfg, R.load_png_u16(os.path.join(golden, "depth.png")), cam, int(camera.get("seed", 0)),
                           json.loads(meta["vkpose.objects"]), choose, rtol, color=color)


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
    ap.add_argument("--input", choices=("angles", "rgb"), help="convert.py --input (required for YCB-Video)")
    ap.add_argument("--color", help="the colour image (RGB PNG), for checkpoints trained on colour")
    ap.add_argument("--vkpose", default=DEFAULT_VKPOSE)
    ap.add_argument("--rtol", type=float, default=1e-3)
    ap.add_argument("--precision", choices=("fp32", "fp16"), default="fp32",
                    help="the network's storage in vkpose (fp16: fp16 tolerances, see FP16_RTOL)")
    a = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="vkpose_verify_")
    stage_rtol, uncaught = None, 0
    try:
        if a.golden:
            ref, _ = vkpw.load(os.path.join(a.golden, "golden.safetensors"))
            with open(os.path.join(a.golden, "camera.json")) as f:
                k = json.load(f)
            cam = [float(k[n]) for n in ("fx", "fy", "cx", "cy")]
            write_indices(ref, os.path.join(tmp, "indices.safetensors"))
            _, meta = vkpw.load(os.path.join(a.golden, "model.vkpw"))
            angles = write_angles(ref, json.loads(meta["vkpose.config"]), os.path.join(tmp, "angles.safetensors"))
            color = os.path.join(a.golden, "color.png")
            dump = run_vkpose(a.vkpose, os.path.join(a.golden, "model.vkpw"), os.path.join(a.golden, "depth.png"),
                              cam, os.path.join(a.golden, "choose.bin"), os.path.join(tmp, "indices.safetensors"),
                              os.path.join(tmp, "dump.safetensors"), color if os.path.exists(color) else None,
                              a.precision, angles)
            if a.precision == "fp16":
                stage_rtol, uncaught = golden_fp16_tolerances(a.golden, k, a.rtol)
        else:
            if not (a.checkpoint and a.depth and a.camera):
                ap.error("CHECKPOINT, --depth and --camera are required (or --golden DIR)")
            if not (os.path.isfile(a.vkpose) and os.access(a.vkpose, os.X_OK)):
                raise FileNotFoundError("vkpose executable not found at %s (build the engine first, or pass --vkpose)"
                                        % a.vkpose)
            from weights_converter import checkpoint
            from weights_converter.conversion import convert
            from weights_converter.reference import pipeline, render as R
            cam = parse_camera(a.camera)
            mpath = os.path.join(tmp, "model.vkpw")
            meta = convert.convert(a.checkpoint, mpath, a.config, a.object, image_input=a.input)
            cfg = json.loads(meta["vkpose.config"])
            color = None
            if cfg["image_modality"] == "rgb":
                if not a.color:
                    raise FileNotFoundError("the checkpoint sees the colour image (--input rgb): give it with --color")
                import cv2
                bgr = cv2.imread(a.color, cv2.IMREAD_COLOR)
                if bgr is None:
                    raise FileNotFoundError("%s: cannot read the colour image" % a.color)
                color = np.ascontiguousarray(bgr[:, :, ::-1])
            raw = R.load_png_u16(a.depth).astype(np.float64)
            unit_mm = cfg["depth_to_m"] * 1000.0                # model's raw unit in mm
            depth = np.clip(np.round(raw * a.depth_scale / unit_mm), 0, 65535).astype(np.uint16)
            dpath = os.path.join(tmp, "depth.png")
            R.save_png_u16(dpath, depth)
            model, _ = checkpoint.load_model(a.checkpoint, cfg)
            ref, pre, _ = pipeline.run(model, cfg, depth, cam, a.seed, json.loads(meta["vkpose.objects"]), color=color)
            cpath = os.path.join(tmp, "choose.bin")
            pre["choose"][0, 0].astype("<i4").tofile(cpath)
            ipath = os.path.join(tmp, "indices.safetensors")
            write_indices(ref, ipath)
            angles = write_angles(ref, cfg, os.path.join(tmp, "angles.safetensors"))
            dump = run_vkpose(a.vkpose, mpath, dpath, cam, cpath, ipath, os.path.join(tmp, "dump.safetensors"),
                              a.color if color is not None else None, a.precision, angles)
            if a.precision == "fp16":
                stage_rtol, uncaught = fp16_tolerances(model, cfg, depth, cam, a.seed, json.loads(meta["vkpose.objects"]),
                                                       pre["choose"][0, 0], a.rtol, color=color)
        fails = compare(ref, dump, a.rtol, stage_rtol=stage_rtol) + uncaught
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
