#!/usr/bin/python3
"""Convert an official SwinDePose checkpoint to a vkpose weights file (.vkpw), or re-annotate one.

    convert.py CHECKPOINT -o model.vkpw [--config lm|ycb|tiny|small|cfg.json]
               [--object ape] [--fp16] [--input angles|rgb]
               [--input-camera fx,fy,cx,cy,WxH[,window]]
               [--mesh obj.ply | --mesh-dir DIR] [--mesh-unit mm|m] [--surface-points 3000]
    convert.py model.vkpw -o out.vkpw [--config NAME|cfg.json] [--input-camera ...] [--mesh ... ]

--input: what the checkpoint's image branch was trained on: the normal-angle image made
from depth ("angles", the LineMod loader) or the colour image ("rgb", what the released
YCB-Video loader feeds: swin_de_pose/datasets/ycb/ycb_dataset.py Dataset.get_item; weights_converter/README.md, "The official code: findings"). Required for YCB-Video checkpoints, whose modality
the checkpoint cannot tell; LineMod-style checkpoints default to angles.

--input-camera: the camera the model was trained for, stored as the config's input_camera:
pinhole fx, fy, cx, cy in pixels, the frame size WxH, and ",window" when the network's input is
a window cut anywhere out of such a frame (then the frame must be larger than the input;
without it the frame is the input). Default: the config's own input_camera (every
reference/config.py entry has one; a config .json file may lack it, and then none is written).

--mesh / --mesh-dir: embed each object's surface, surface.<class_index>.points and .normals
(F32 [M,3], object frame, metres): M = --surface-points points drawn uniformly by area, with
their faces' outward unit normals. --mesh: one PLY for a one-object (LineMod-style) model;
--mesh-dir: BOP obj_%06d.ply by object id (objects without a file are listed in a warning).
--mesh-unit: the PLY's unit (default mm, as BOP and LineMod meshes are); the scaled mesh's
extent is checked against the object's diameter.

CHECKPOINT: the official training checkpoint (dict with model_state, epoch,
it, best_prec, optimizer_state, amp), a bare state_dict, or either with
`module.` prefixes.  Layout rules: see LAYOUT below and ../README.md.
A converted .vkpw as CHECKPOINT is re-annotated: its network tensors are copied byte for byte,
the surface tensors added or replaced (--mesh / --mesh-dir), the config's input_camera taken from
--config's entry or --input-camera (else kept), the data checksum recomputed, the other metadata
kept.
"""
import argparse
import hashlib
import json
import math
import os
import struct
import sys

import numpy as np
import torch.nn as nn

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter import checkpoint as CK  # noqa: E402
from weights_converter import vkpw  # noqa: E402
from weights_converter.reference import model as M  # noqa: E402
from weights_converter.reference import render as R  # noqa: E402
from weights_converter.conversion import surface as S  # noqa: E402

FORMAT_VERSION = "1"

LAYOUT = {
    "version": 1,
    "linear": "[in, out] (transposed from torch [out, in])",
    "conv_kxk": "[kh, kw, in, out] (from torch [out, in, kh, kw]); GEMM K index = (ky*kw + kx)*in + ci",
    "conv_1x1": "[in, out] (Conv1d [out,in,1] / Conv2d [out,in,1,1])",
    "bn_folded": True,
    "bn_fold": "W' = W*g/sqrt(var+eps) per out channel, b' = beta + (b - mean)*g/sqrt(var+eps); "
               "stored as <conv>.weight [in,out] + <conv>.bias [out]; BN keys dropped",
    "bn_eps": {"randla (*.bn.bn.*)": 1e-6, "heads (*.normlayer.bn.*)": 1e-5},
    "relative_position_bias_table": "[(2w-1)^2, heads], kept; relative_position_index verified and dropped",
    "layernorm": "weight [C], bias [C] unchanged",
    "dropped": ["*.relative_position_index", "*.num_batches_tracked", "psp_head.conv_seg.*",
                "BatchNorm weight/bias/running_mean/running_var (folded)"],
    "fp16": "with --fp16 only conv/linear .weight tensors (ndim >= 2) are F16; biases, norms and "
            "relative_position_bias_table stay F32",
}


class ConversionError(Exception):
    pass


INPUT_MODALITY = {"angles": "normal_angles", "rgb": "rgb"}


def image_modality(cfg, image_input):
    """The config's image_modality for --input (None: the default, which YCB does not have)."""
    if image_input is None:
        if cfg["dataset"] == "ycb":
            raise ConversionError("a YCB-Video checkpoint needs --input angles|rgb: the released YCB loader "
                                  "feeds the colour image (rgb), a depth-only training the normal-angle image "
                                  "(angles), and the checkpoint cannot tell which")
        return cfg["image_modality"]
    if image_input not in INPUT_MODALITY:
        raise ConversionError("--input must be angles or rgb, not %r" % image_input)
    return INPUT_MODALITY[image_input]


def _np64(t):
    return t.detach().double().numpy()


def convert_state_dict(sd, cfg, fp16=False):
    """-> ordered dict name -> numpy array (vkpw layout). sd must be validated."""
    model = M.SwinDePose(cfg)
    out = {}
    done = set()

    def put(name, arr, is_weight=False):
        a = np.ascontiguousarray(arr, dtype=np.float32)
        if fp16 and is_weight and a.ndim >= 2:
            a = a.astype(np.float16)
        out[name] = a

    rconv_prefixes = []
    for mname, mod in model.named_modules():
        p = mname + "."
        if any(p.startswith(q) for q in rconv_prefixes):
            continue                                        # children of a folded conv block
        if isinstance(mod, M.RConv):
            rconv_prefixes.append(p)
            w = _np64(sd[p + "conv.weight"])
            w = w.reshape(w.shape[0], w.shape[1])            # [out,in]
            if mod.bn_name:
                bp = p + mod.bn_name + ".bn."
                eps = mod._modules[mod.bn_name].bn.eps
                g, beta = _np64(sd[bp + "weight"]), _np64(sd[bp + "bias"])
                mean, var = _np64(sd[bp + "running_mean"]), _np64(sd[bp + "running_var"])
                b = _np64(sd[p + "conv.bias"]) if (p + "conv.bias") in sd else np.zeros(w.shape[0])
                s = g / np.sqrt(var + eps)
                w = w * s[:, None]
                b = beta + (b - mean) * s
                for k in ("weight", "bias", "running_mean", "running_var", "num_batches_tracked"):
                    done.add(bp + k)
            else:
                b = _np64(sd[p + "conv.bias"]) if (p + "conv.bias") in sd else np.zeros(w.shape[0])
            put(p + "conv.weight", w.T, True)
            put(p + "conv.bias", b)
            done.update([p + "conv.weight", p + "conv.bias"])
        elif isinstance(mod, M.WindowMSA):
            put(p + "relative_position_bias_table", _np64(sd[p + "relative_position_bias_table"]))
            done.update([p + "relative_position_bias_table", p + "relative_position_index"])
        elif isinstance(mod, nn.Linear):
            put(p + "weight", _np64(sd[p + "weight"]).T, True)
            done.add(p + "weight")
            if mod.bias is not None:
                put(p + "bias", _np64(sd[p + "bias"]))
                done.add(p + "bias")
        elif isinstance(mod, (nn.Conv1d, nn.Conv2d)):
            if mname == "psp_head.conv_seg":
                done.update([p + "weight", p + "bias"])
                continue
            w = _np64(sd[p + "weight"])
            if w.ndim == 4 and (w.shape[2] > 1 or w.shape[3] > 1):
                put(p + "weight", w.transpose(2, 3, 1, 0), True)   # [kh,kw,in,out]
            else:
                put(p + "weight", w.reshape(w.shape[0], w.shape[1]).T, True)
            done.add(p + "weight")
            if mod.bias is not None:
                put(p + "bias", _np64(sd[p + "bias"]))
                done.add(p + "bias")
        elif isinstance(mod, nn.LayerNorm):
            put(p + "weight", _np64(sd[p + "weight"]))
            put(p + "bias", _np64(sd[p + "bias"]))
            done.update([p + "weight", p + "bias"])
    left = [k for k in sd if k not in done]
    if left:
        raise ConversionError("internal: keys not handled by the converter: %s" % ", ".join(left))
    return out


def objects_metadata(cfg, object_name=None):
    """(objects list, class_names)."""
    if cfg["dataset"] == "ycb":
        names, radius = R.ycb_classes()
        if cfg["n_classes"] != len(names) + 1:
            raise ConversionError("ycb config expects %d classes, classes.txt has %d" % (cfg["n_classes"], len(names)))
        objs = []
        sym = {13, 16, 19, 20, 21}
        for i, n in enumerate(names):
            kps, ctr = R.ycb_keypoints(n)
            objs.append({"name": n, "id": i + 1, "class_index": i + 1, "keypoints": kps.tolist(),
                         "center": ctr.tolist(), "diameter": R.ycb_diameter_m(n), "radius": radius[i],
                         "symmetric": (i + 1) in sym})
        return objs, ["background"] + names
    if object_name is None:
        raise ConversionError("a LineMod-style checkpoint (%d classes) needs --object NAME (one of %s)"
                              % (cfg["n_classes"], ", ".join(sorted(R.LM_OBJ))))
    if object_name not in R.LM_OBJ:
        raise ConversionError("unknown LineMod object %r (known: %s)" % (object_name, ", ".join(sorted(R.LM_OBJ))))
    oid = R.LM_OBJ[object_name]
    kps, ctr = R.lm_keypoints(object_name)
    if cfg["n_kps"] != kps.shape[0]:
        raise ConversionError("config has n_kps=%d but %s has %d keypoints" % (cfg["n_kps"], object_name, kps.shape[0]))
    obj = {"name": object_name, "id": oid, "class_index": 1, "keypoints": kps.tolist(), "center": ctr.tolist(),
           "diameter": R.lm_diameters_m()[oid], "radius": None, "symmetric": oid in (10, 11)}
    return [obj], ["background", object_name]


def build_metadata(cfg, objects, class_names, sha, fp16):
    return {
        "vkpose.format": FORMAT_VERSION,
        "vkpose.config": json.dumps(cfg, sort_keys=True),
        "vkpose.layout": json.dumps(LAYOUT, sort_keys=True),
        "vkpose.objects": json.dumps(objects),
        "vkpose.class_names": json.dumps(class_names),
        "vkpose.source_sha256": sha,
        "vkpose.dtype": "F16" if fp16 else "F32",
    }


CAMERA_KEYS = ("fx", "fy", "cx", "cy", "frame_width", "frame_height", "window")
MAX_FRAME = 65536


def check_input_camera(cam, cfg, where="input_camera"):
    """input_camera against the config's input size; returns it. Raises ConversionError."""
    if not isinstance(cam, dict) or set(cam) != set(CAMERA_KEYS):
        got = sorted(cam) if isinstance(cam, dict) else type(cam).__name__
        raise ConversionError("%s must have exactly the fields %s, got %s" % (where, ", ".join(CAMERA_KEYS), got))
    for k in ("fx", "fy", "cx", "cy"):
        v = cam[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConversionError("%s.%s = %r: not a finite number" % (where, k, v))
    for k in ("fx", "fy"):
        if cam[k] <= 0:
            raise ConversionError("%s.%s = %r: the focal length must be positive (pixels)" % (where, k, cam[k]))
    for k, need in (("frame_width", cfg["img_w"]), ("frame_height", cfg["img_h"])):
        v = cam[k]
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConversionError("%s.%s = %r: not an integer" % (where, k, v))
        if not need <= v <= MAX_FRAME:
            raise ConversionError("%s.%s = %d: the frame must be at least the network input (%s %d) and at most %d"
                                  % (where, k, v, "img_w" if k == "frame_width" else "img_h", need, MAX_FRAME))
    if not isinstance(cam["window"], bool):
        raise ConversionError("%s.window = %r: not true/false" % (where, cam["window"]))
    larger = cam["frame_width"] > cfg["img_w"] or cam["frame_height"] > cfg["img_h"]
    if cam["window"] and not larger:
        raise ConversionError("%s: window needs a frame larger than the %dx%d input, got %dx%d"
                              % (where, cfg["img_w"], cfg["img_h"], cam["frame_width"], cam["frame_height"]))
    if not cam["window"] and larger:
        raise ConversionError("%s: a whole-frame model's frame is its %dx%d input, got %dx%d (add ',window' "
                              "if the input is a window of that frame)"
                              % (where, cfg["img_w"], cfg["img_h"], cam["frame_width"], cam["frame_height"]))
    return cam


def parse_input_camera(spec):
    """'fx,fy,cx,cy,WxH[,window]' -> the input_camera dict (not yet checked against a config)."""
    parts = [p.strip() for p in str(spec).split(",")]
    window = False
    if len(parts) == 6 and parts[5] == "window":
        window = True
        parts = parts[:5]
    if len(parts) != 5:
        raise ConversionError("--input-camera %r: expected fx,fy,cx,cy,WxH[,window]" % spec)
    try:
        fx, fy, cx, cy = (float(p) for p in parts[:4])
        w, h = (int(x) for x in parts[4].lower().split("x"))
    except ValueError:
        raise ConversionError("--input-camera %r: expected fx,fy,cx,cy,WxH[,window] (numbers, integer sizes)" % spec)
    return {"fx": fx, "fy": fy, "cx": cx, "cy": cy, "frame_width": w, "frame_height": h, "window": window}


def _warn(msg):
    print("convert.py: warning: %s" % msg, file=sys.stderr)


MESH_SCALE = {"mm": 0.001, "m": 1.0}


def surface_tensors(objects, mesh=None, mesh_dir=None, points=3000, unit="mm", seed=0):
    """-> (ordered dict surface.<class_index>.points/.normals -> F32 [M,3], vkpose.surface dict)."""
    if mesh and mesh_dir:
        raise ConversionError("give --mesh or --mesh-dir, not both")
    if unit not in MESH_SCALE:
        raise ConversionError("--mesh-unit must be mm or m, not %r" % unit)
    if isinstance(points, bool) or not isinstance(points, int) or not S.MIN_POINTS <= points <= S.MAX_POINTS:
        raise ConversionError("--surface-points must be an integer in [%d, %d], got %r"
                              % (S.MIN_POINTS, S.MAX_POINTS, points))
    if mesh:
        if len(objects) != 1:
            raise ConversionError("--mesh is for a one-object (LineMod-style) model; this one has %d objects: "
                                  "use --mesh-dir DIR (BOP obj_%%06d.ply by object id)" % len(objects))
        files = {objects[0]["class_index"]: mesh}
    else:
        if not os.path.isdir(mesh_dir):
            raise ConversionError("--mesh-dir %s: no such directory" % mesh_dir)
        files, missing = {}, []
        for o in objects:
            f = os.path.join(mesh_dir, "obj_%06d.ply" % o["id"])
            if os.path.isfile(f):
                files[o["class_index"]] = f
            else:
                missing.append("%s (id %d)" % (o["name"], o["id"]))
        if not files:
            raise ConversionError("--mesh-dir %s: none of the objects has a mesh obj_%%06d.ply (by object id)" % mesh_dir)
        if missing:
            _warn("no mesh in %s for %d object(s), no surface for them: %s" % (mesh_dir, len(missing), ", ".join(missing)))
    by_ci = {o["class_index"]: o for o in objects}
    out = {}
    for ci in sorted(files):
        path, obj = files[ci], by_ci[ci]
        try:
            v, f = S.load_ply(path)
            v = v * MESH_SCALE[unit]
            S.check_mesh(v, f, path)                       # faces, finite vertices, indices, area
            side, diag = S.bbox_extent(v)
            d = obj.get("diameter")
            # the mesh's diameter lies in [largest bbox side, bbox diagonal]; a factor 2 beyond that
            # cannot be a different mesh of the same object, and a wrong unit is a factor 1000
            if d and not (side / 2.0 <= d <= 2.0 * diag):
                raise ConversionError(
                    "%s: the mesh scaled as %s spans %.4g m (bounding-box diagonal) but %s's diameter is %.4g m: "
                    "wrong --mesh-unit (mm|m) or the wrong mesh?" % (path, unit, diag, obj["name"], d))
            if S.signed_volume(v, f) < 0:
                _warn("%s: negative signed volume: the faces look wound inward; the normals follow the winding" % path)
            p, n = S.sample_surface(v, f, points, [seed, ci], path)
        except ValueError as e:
            raise ConversionError(str(e))
        out["surface.%d.points" % ci] = p
        out["surface.%d.normals" % ci] = n
    names = {str(ci): os.path.basename(files[ci]) for ci in sorted(files)}
    source = os.path.basename(mesh) if mesh else (
        names[next(iter(names))] if len(names) == 1 else os.path.basename(os.path.normpath(mesh_dir)) + "/obj_%06d.ply")
    meta = {"points": points, "source": source, "unit": "m", "mesh_unit": unit, "normals": "face",
            "sampling": "area-uniform", "seed": seed, "files": names}
    return out, meta


def is_vkpw(path):
    """True when path holds a vkpw/safetensors container (a JSON header after its u64 length)."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
            if len(head) < 8:
                return False
            (hl,) = struct.unpack("<Q", head)
            if hl < 2 or hl > os.path.getsize(path) - 8 or hl > 1 << 30:
                return False
            h = json.loads(f.read(hl).decode("utf-8"))
        return isinstance(h, dict)
    except (OSError, ValueError, UnicodeDecodeError):
        return False


def _config_differences(a, b, ignore=("input_camera", "image_modality", "name")):
    return sorted(k for k in set(a) | set(b) if k not in ignore and a.get(k) != b.get(k))


def reannotate(src, out_path, config=None, input_camera=None, mesh=None, mesh_dir=None, surface_points=3000,
               mesh_unit="mm", surface_seed=0):
    """Rewrite the converted file src: its network tensors byte for byte, new surface tensors
    (mesh / mesh_dir) or the old ones, input_camera from config's entry or input_camera (else
    kept), the data checksum recomputed, other metadata kept. Returns the metadata."""
    try:
        tensors, meta = vkpw.load(src)
        order = vkpw.tensor_order(src)
    except vkpw.FormatError as e:
        raise ConversionError(str(e))
    for k in ("vkpose.format", "vkpose.config", "vkpose.objects"):
        if k not in meta:
            raise ConversionError("%s: not a converted vkpose weights file (no %s metadata)" % (src, k))
    cfg = json.loads(meta["vkpose.config"])
    objects = json.loads(meta["vkpose.objects"])
    if config is not None:
        ref = CK.resolve_config(config)
        diff = _config_differences(cfg, ref)
        if diff:
            raise ConversionError("%s: its network differs from config '%s' in: %s"
                                  % (src, ref.get("name"), ", ".join(diff)))
        if "input_camera" not in ref:
            raise ConversionError("config '%s' has no input_camera to take" % ref.get("name"))
        cfg["input_camera"] = ref["input_camera"]
    if input_camera is not None:
        cfg["input_camera"] = parse_input_camera(input_camera) if isinstance(input_camera, str) else dict(input_camera)
    if "input_camera" in cfg:
        check_input_camera(cfg["input_camera"], cfg)
    out = {k: tensors[k] for k in order if not k.startswith("surface.")}
    new_meta = {k: v for k, v in meta.items() if k != "vkpose.data_sha256"}
    if mesh or mesh_dir:
        surf, smeta = surface_tensors(objects, mesh, mesh_dir, surface_points, mesh_unit, surface_seed)
        out.update(surf)
        new_meta["vkpose.surface"] = json.dumps(smeta, sort_keys=True)
    else:
        out.update((k, tensors[k]) for k in order if k.startswith("surface."))
    new_meta["vkpose.config"] = json.dumps(cfg, sort_keys=True)
    vkpw.save(out_path, out, new_meta, data_checksum=True)
    return vkpw.load(out_path)[1]


def convert(src, out_path, config=None, object_name=None, fp16=False, image_input=None, input_camera=None,
            mesh=None, mesh_dir=None, surface_points=3000, mesh_unit="mm", surface_seed=0):
    """src: checkpoint path or an in-memory checkpoint/state_dict; image_input: --input;
    input_camera: --input-camera (a string or the dict); mesh / mesh_dir: --mesh / --mesh-dir.
    Returns the metadata."""
    if isinstance(src, str):
        sd, sha = CK.load_state_dict(src)
        label = src
    else:
        sd = CK.extract_state_dict(src)
        label = "<state_dict>"
        h = hashlib.sha256()
        for k, v in sd.items():
            h.update(k.encode()); h.update(v.detach().cpu().contiguous().numpy().tobytes())
        sha = h.hexdigest()
    cfg = CK.resolve_config(config, sd)
    cfg["image_modality"] = image_modality(cfg, image_input)
    if input_camera is not None:
        cfg["input_camera"] = parse_input_camera(input_camera) if isinstance(input_camera, str) else dict(input_camera)
    if "input_camera" in cfg:
        check_input_camera(cfg["input_camera"], cfg)
    CK.validate(sd, cfg, label)
    objects, class_names = objects_metadata(cfg, object_name)
    tensors = convert_state_dict(sd, cfg, fp16)
    meta = build_metadata(cfg, objects, class_names, sha, fp16)
    if mesh or mesh_dir:
        surf, smeta = surface_tensors(objects, mesh, mesh_dir, surface_points, mesh_unit, surface_seed)
        tensors.update(surf)                               # always F32, also with --fp16
        meta["vkpose.surface"] = json.dumps(smeta, sort_keys=True)
    vkpw.save(out_path, tensors, meta, data_checksum=True)
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", help="an official checkpoint, or a converted .vkpw to re-annotate")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--config", default=None,
                    help="lm | ycb | tiny | tiny_rgb | small | path/to/config.json (default: from class count; "
                         "re-annotating: the entry whose input_camera to take)")
    ap.add_argument("--object", default=None, help="LineMod object name (LineMod-style checkpoints)")
    ap.add_argument("--fp16", action="store_true", help="store conv/linear weights as F16")
    ap.add_argument("--input", default=None, choices=sorted(INPUT_MODALITY),
                    help="the image the checkpoint was trained on (required for YCB-Video)")
    ap.add_argument("--input-camera", default=None, metavar="fx,fy,cx,cy,WxH[,window]",
                    help="the camera the model was trained for (default: the config's input_camera)")
    ap.add_argument("--mesh", default=None, help="the object's PLY mesh (one-object models)")
    ap.add_argument("--mesh-dir", default=None, help="a BOP models directory: obj_%%06d.ply by object id")
    ap.add_argument("--mesh-unit", default="mm", choices=sorted(MESH_SCALE), help="the PLY's unit (default mm)")
    ap.add_argument("--surface-points", type=int, default=3000,
                    help="surface points per object, %d..%d (default 3000)" % (S.MIN_POINTS, S.MAX_POINTS))
    ap.add_argument("--surface-seed", type=int, default=0, help="seed of the surface sampling (default 0)")
    a = ap.parse_args(argv)
    surf = dict(mesh=a.mesh, mesh_dir=a.mesh_dir, surface_points=a.surface_points, mesh_unit=a.mesh_unit,
                surface_seed=a.surface_seed)
    try:
        if is_vkpw(a.checkpoint):
            bad = [o for o, v in (("--object", a.object), ("--fp16", a.fp16), ("--input", a.input)) if v]
            if bad:
                raise ConversionError("%s is a converted file: re-annotating keeps its network and objects, "
                                      "so %s cannot apply" % (a.checkpoint, ", ".join(bad)))
            meta = reannotate(a.checkpoint, a.output, a.config, a.input_camera, **surf)
        else:
            meta = convert(a.checkpoint, a.output, a.config, a.object, a.fp16, a.input, a.input_camera, **surf)
    except (ConversionError, CK.CheckpointError, vkpw.FormatError) as e:
        print("convert.py: error: %s" % e, file=sys.stderr)
        return 2
    cfg = json.loads(meta["vkpose.config"])
    extra = ""
    if "vkpose.surface" in meta:
        extra = ", surface %d points x %d object(s)" % (json.loads(meta["vkpose.surface"])["points"],
                                                        len(json.loads(meta["vkpose.surface"])["files"]))
    print("wrote %s (config %s, %s%s, %d bytes)" % (a.output, cfg["name"], meta["vkpose.dtype"], extra,
                                                    os.path.getsize(a.output)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
