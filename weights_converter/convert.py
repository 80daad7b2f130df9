#!/usr/bin/python3
"""Convert an official SwinDePose checkpoint to a vkpose weights file (.vkpw).

    convert.py CHECKPOINT -o model.vkpw [--config lm|ycb|tiny|cfg.json]
               [--object ape] [--fp16] [--input angles|rgb]

--input: what the checkpoint's image branch was trained on: the normal-angle image made
from depth ("angles", the LineMod loader) or the colour image ("rgb", what the released
YCB-Video loader feeds, spec §10 #1). Required for YCB-Video checkpoints, whose modality
the checkpoint cannot tell; LineMod-style checkpoints default to angles.

CHECKPOINT: the official training checkpoint (dict with model_state, epoch,
it, best_prec, optimizer_state, amp), a bare state_dict, or either with
`module.` prefixes.  Layout rules: see LAYOUT below and NOTES.md.
"""
import argparse
import hashlib
import json
import os
import sys

import numpy as np
import torch
import torch.nn as nn

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import vkpw  # noqa: E402
from reference import config as C  # noqa: E402
from reference import model as M  # noqa: E402
from reference import render as R  # noqa: E402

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


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for b in iter(lambda: f.read(1 << 20), b""):
            h.update(b)
    return h.hexdigest()


def load_checkpoint(path):
    """Return (state_dict, sha256). Raises ConversionError with a clear message."""
    if not os.path.isfile(path):
        raise ConversionError("%s: no such file" % path)
    try:
        obj = torch.load(path, map_location="cpu")
    except Exception as e:  # truncated / corrupt zip or pickle
        raise ConversionError("%s: cannot read checkpoint (truncated or corrupt file?): %s: %s"
                              % (path, type(e).__name__, e))
    return extract_state_dict(obj, path), sha256_file(path)


def extract_state_dict(obj, path="<checkpoint>"):
    if isinstance(obj, dict) and "model_state" in obj:
        sd = obj["model_state"]
    elif isinstance(obj, dict) and "state_dict" in obj and isinstance(obj["state_dict"], dict):
        sd = obj["state_dict"]
    else:
        sd = obj
    if not isinstance(sd, dict) or not sd:
        raise ConversionError("%s: no state_dict found (expected a dict with 'model_state', or a state_dict)" % path)
    bad = [k for k, v in sd.items() if not torch.is_tensor(v)]
    if bad:
        raise ConversionError("%s: state_dict entries that are not tensors: %s" % (path, ", ".join(map(str, bad[:20]))))
    out = {}
    for k, v in sd.items():
        k2 = k[len("module."):] if k.startswith("module.") else k
        out[k2] = v
    return out


def n_classes_of(sd):
    w = sd.get("rgbd_seg_layer.3.conv.weight")
    return None if w is None else int(w.shape[0])


def validate(sd, cfg, path="<checkpoint>"):
    """Keys / shapes / dtypes / finiteness against the reference model of cfg."""
    ref = M.SwinDePose(cfg).state_dict()
    ncls = n_classes_of(sd)
    if ncls is not None and ncls != cfg["n_classes"]:
        raise ConversionError(
            "%s: wrong class count: checkpoint has %d classes (rgbd_seg_layer.3.conv.weight %s) but config '%s' "
            "expects %d" % (path, ncls, list(sd["rgbd_seg_layer.3.conv.weight"].shape), cfg["name"], cfg["n_classes"]))
    missing = [k for k in ref if k not in sd]
    unexpected = [k for k in sd if k not in ref]
    misshapen = ["%s: checkpoint %s %s, expected %s %s" % (k, list(sd[k].shape), str(sd[k].dtype).replace("torch.", ""),
                                                            list(ref[k].shape), str(ref[k].dtype).replace("torch.", ""))
                 for k in ref if k in sd and (tuple(sd[k].shape) != tuple(ref[k].shape) or sd[k].dtype != ref[k].dtype)]
    problems = []
    if missing:
        problems.append("missing keys (%d):\n    %s" % (len(missing), "\n    ".join(missing)))
    if unexpected:
        problems.append("unexpected keys (%d):\n    %s" % (len(unexpected), "\n    ".join(unexpected)))
    if misshapen:
        problems.append("misshapen keys (%d):\n    %s" % (len(misshapen), "\n    ".join(misshapen)))
    if problems:
        raise ConversionError("%s does not match the SwinDePose '%s' configuration:\n  %s"
                              % (path, cfg["name"], "\n  ".join(problems)))
    nonfinite = [k for k, v in sd.items() if v.is_floating_point() and not torch.isfinite(v).all()]
    if nonfinite:
        raise ConversionError("%s: non-finite (NaN/Inf) values in: %s" % (path, ", ".join(nonfinite)))
    ws = cfg["window_size"]
    expect = M.rel_position_index_closed_form(ws)
    badidx = [k for k in sd if k.endswith("relative_position_index") and not torch.equal(sd[k].long(), expect)]
    if badidx:
        raise ConversionError("%s: relative_position_index differs from the recomputed index (window %d) in: %s"
                              % (path, ws, ", ".join(badidx)))
    return ref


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


def resolve_config(spec, sd):
    if spec is None:
        n = n_classes_of(sd)
        if n == 2:
            return C.get_config("lm")
        if n == 22:
            return C.get_config("ycb")
        raise ConversionError("cannot infer the configuration from the class count %r; pass --config" % n)
    if spec.endswith(".json"):
        with open(spec) as f:
            return C.get_config(json.load(f))
    try:
        return C.get_config(spec)
    except KeyError as e:
        raise ConversionError(str(e))


def convert(src, out_path, config=None, object_name=None, fp16=False, image_input=None):
    """src: checkpoint path or an in-memory checkpoint/state_dict; image_input: --input.
    Returns the metadata."""
    if isinstance(src, str):
        sd, sha = load_checkpoint(src)
        label = src
    else:
        sd = extract_state_dict(src)
        label = "<state_dict>"
        h = hashlib.sha256()
        for k, v in sd.items():
            h.update(k.encode()); h.update(v.detach().cpu().contiguous().numpy().tobytes())
        sha = h.hexdigest()
    cfg = resolve_config(config, sd) if not isinstance(config, dict) else dict(config)
    cfg["image_modality"] = image_modality(cfg, image_input)
    validate(sd, cfg, label)
    objects, class_names = objects_metadata(cfg, object_name)
    tensors = convert_state_dict(sd, cfg, fp16)
    meta = build_metadata(cfg, objects, class_names, sha, fp16)
    vkpw.save(out_path, tensors, meta, data_checksum=True)
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--config", default=None, help="lm | ycb | tiny | path/to/config.json (default: from class count)")
    ap.add_argument("--object", default=None, help="LineMod object name (LineMod-style checkpoints)")
    ap.add_argument("--fp16", action="store_true", help="store conv/linear weights as F16")
    ap.add_argument("--input", default=None, choices=sorted(INPUT_MODALITY),
                    help="the image the checkpoint was trained on (required for YCB-Video)")
    a = ap.parse_args(argv)
    try:
        meta = convert(a.checkpoint, a.output, a.config, a.object, a.fp16, a.input)
    except (ConversionError, vkpw.FormatError) as e:
        print("convert.py: error: %s" % e, file=sys.stderr)
        return 2
    cfg = json.loads(meta["vkpose.config"])
    print("wrote %s (config %s, %s, %d bytes)" % (a.output, cfg["name"], meta["vkpose.dtype"], os.path.getsize(a.output)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
