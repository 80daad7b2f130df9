"""The test data the weights_converter tests share (not a test itself)."""
import os

from weights_converter import REPO

WC = os.path.join(REPO, "weights_converter")
TINY = os.path.join(REPO, "tests", "data", "tiny")
OFFICIAL_KEYS = os.path.join(REPO, "tests", "data", "official")


def script(path):
    """The file of a weights_converter script, e.g. script("conversion/convert.py")."""
    return os.path.join(WC, path)


def official_key_list(name):
    """[(key, shape list, dtype)] from tests/data/official/official_state_dict_<name>.txt"""
    path = os.path.join(OFFICIAL_KEYS, "official_state_dict_%s.txt" % name)
    out = []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            k, sh, dt = line.split()
            out.append((k, [int(x) for x in sh.strip("[]").split(",") if x], dt))
    return out


def golden_inputs(g):
    import numpy as np
    import torch
    d = {}
    for k, v in g.items():
        if k.startswith("pre.") and (k.startswith("pre.cld") or k == "pre.choose"):
            d[k[4:]] = torch.from_numpy(v.astype(np.int64)) if v.dtype.kind in "iu" else torch.from_numpy(v)
    d["nrm_angles"] = torch.from_numpy(g["pre.nrm_angles"].astype(np.float32))
    return d
