"""SwinDePose checkpoints and the configuration they are built with: the one place that reads
and writes a `.pth.tar`, resolves a `--config` and builds the reference model from a checkpoint.

A checkpoint is the official training dict (`model_state`, `epoch`, `it`, `best_prec`,
`optimizer_state`, `amp`), a bare state_dict, or either one with `module.` prefixes.
"""
import hashlib
import json
import os

import torch

from weights_converter.reference import config as C
from weights_converter.reference import model as M


class CheckpointError(Exception):
    """A checkpoint or configuration that cannot be used; the message names the file and the problem."""


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for b in iter(lambda: f.read(1 << 20), b""):
            h.update(b)
    return h.hexdigest()


def load_state_dict(path):
    """(state_dict without `module.` prefixes, the file's SHA-256)."""
    if not os.path.isfile(path):
        raise CheckpointError("%s: no such file" % path)
    try:
        obj = torch.load(path, map_location="cpu")
    except Exception as e:  # truncated / corrupt zip or pickle
        raise CheckpointError("%s: cannot read checkpoint (truncated or corrupt file?): %s: %s"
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
        raise CheckpointError("%s: no state_dict found (expected a dict with 'model_state', or a state_dict)" % path)
    bad = [k for k, v in sd.items() if not torch.is_tensor(v)]
    if bad:
        raise CheckpointError("%s: state_dict entries that are not tensors: %s" % (path, ", ".join(map(str, bad[:20]))))
    return {(k[len("module."):] if k.startswith("module.") else k): v for k, v in sd.items()}


def n_classes_of(sd):
    w = sd.get("rgbd_seg_layer.3.conv.weight")
    return None if w is None else int(w.shape[0])


def resolve_config(spec, sd=None):
    """The configuration for `--config` = spec: a reference/config.py name, a config .json file,
    a dict (copied), or None: from the state_dict's class count (2: lm, 22: ycb)."""
    if isinstance(spec, dict):
        return C.get_config(spec)
    if spec is None:
        n = None if sd is None else n_classes_of(sd)
        if n == 2:
            return C.get_config("lm")
        if n == 22:
            return C.get_config("ycb")
        raise CheckpointError("cannot infer the configuration from the class count %r; pass --config" % n)
    if spec.endswith(".json"):
        try:
            with open(spec) as f:
                return C.get_config(json.load(f))
        except (OSError, ValueError) as e:
            raise CheckpointError("%s: cannot read the configuration: %s" % (spec, e))
    try:
        return C.get_config(spec)
    except KeyError as e:
        raise CheckpointError(e.args[0])


def validate(sd, cfg, path="<checkpoint>"):
    """Keys / shapes / dtypes / finiteness against the reference model of cfg; one error lists
    every missing, unexpected and misshapen key."""
    ref = M.SwinDePose(cfg).state_dict()
    ncls = n_classes_of(sd)
    if ncls is not None and ncls != cfg["n_classes"]:
        raise CheckpointError(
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
        raise CheckpointError("%s does not match the SwinDePose '%s' configuration:\n  %s"
                              % (path, cfg["name"], "\n  ".join(problems)))
    nonfinite = [k for k, v in sd.items() if v.is_floating_point() and not torch.isfinite(v).all()]
    if nonfinite:
        raise CheckpointError("%s: non-finite (NaN/Inf) values in: %s" % (path, ", ".join(nonfinite)))
    ws = cfg["window_size"]
    expect = M.rel_position_index_closed_form(ws)
    badidx = [k for k in sd if k.endswith("relative_position_index") and not torch.equal(sd[k].long(), expect)]
    if badidx:
        raise CheckpointError("%s: relative_position_index differs from the recomputed index (window %d) in: %s"
                              % (path, ws, ", ".join(badidx)))
    return ref


def load_model(path, config=None):
    """(the reference SwinDePose in eval mode with the checkpoint's weights, its configuration);
    config: as resolve_config's spec."""
    sd, _ = load_state_dict(path)
    cfg = resolve_config(config, sd)
    validate(sd, cfg, path)
    model = M.SwinDePose(cfg).eval()
    model.load_state_dict(sd)
    return model, cfg


def save(path, model_state, optimizer_state=None, epoch=0, it=0, best_prec=1e9):
    """Writes the official training dict; through a temporary file, so that an interrupted write
    leaves the previous checkpoint in place."""
    state = {"model_state": model_state, "epoch": epoch, "it": it, "best_prec": best_prec,
             "optimizer_state": optimizer_state, "amp": None}
    torch.save(state, path + ".partial")
    os.replace(path + ".partial", path)
