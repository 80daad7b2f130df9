"""Writes a copy of a .vkpw with its metadata or layout changed, for the hostile-input tests.

    patch_model.py IN OUT [--edit PYTHON]... [--misalign] [--checksum]

--edit runs a Python statement with `config` (the vkpose.config dict) and `objects` (the
vkpose.objects list) in scope, e.g. --edit 'config["meanshift_bw"] = float("nan")'.
--misalign moves the first tensor 4 bytes off its 64-byte boundary (header offsets adjusted).
--checksum records vkpose.data_sha256 as convert.py does.
"""
import argparse
import json
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", ".."))
from weights_converter import vkpw  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("inp")
    ap.add_argument("out")
    ap.add_argument("--edit", action="append", default=[])
    ap.add_argument("--misalign", action="store_true")
    ap.add_argument("--checksum", action="store_true")
    a = ap.parse_args()
    tensors, meta = vkpw.load(a.inp)
    scope = {"config": json.loads(meta["vkpose.config"]), "objects": json.loads(meta["vkpose.objects"])}
    for statement in a.edit:
        exec(statement, {}, scope)
    meta["vkpose.config"] = json.dumps(scope["config"])
    meta["vkpose.objects"] = json.dumps(scope["objects"])
    vkpw.save(a.out, tensors, meta, data_checksum=a.checksum)
    if a.misalign:
        with open(a.out, "rb") as f:
            buf = f.read()
        (hl,) = struct.unpack("<Q", buf[:8])
        header = json.loads(buf[8:8 + hl])
        first = min((e for k, e in header.items() if k != "__metadata__"), key=lambda e: e["data_offsets"][0])
        b, e = first["data_offsets"]
        data = buf[8 + hl:]
        # Shift every byte of the blob from the first tensor on by 4; all later offsets move too.
        data = data[:b] + b"\0" * 4 + data[b:]
        for k, ent in header.items():
            if k != "__metadata__":
                ent["data_offsets"] = [ent["data_offsets"][0] + 4, ent["data_offsets"][1] + 4]
        hb = json.dumps(header, separators=(",", ":")).encode()
        hb += b" " * ((-(8 + len(hb))) % 64)
        with open(a.out, "wb") as f:
            f.write(struct.pack("<Q", len(hb)) + hb + data)


if __name__ == "__main__":
    main()
