"""Reader / writer of the vkpose weights format (.vkpw) and of golden dumps.

The container is safetensors-compatible:

    u64 little-endian  header length L (multiple of 8 so that 8+L % 64 == 0)
    L bytes            JSON header (UTF-8), right-padded with spaces
    ...                data blob; every tensor begins at a 64-byte aligned
                       offset (relative to the blob start), tensors sorted by
                       offset, no overlap, zero padding in between

Header: {"__metadata__": {str: str}, name: {"dtype", "shape", "data_offsets"}}.
Only numpy is needed; torch tensors are accepted on write.
"""
import hashlib
import json
import struct

import numpy as np

ALIGN = 64

DTYPES = {
    "F64": np.float64, "F32": np.float32, "F16": np.float16,
    "I64": np.int64, "I32": np.int32, "I16": np.int16, "I8": np.int8,
    "U64": np.uint64, "U32": np.uint32, "U16": np.uint16, "U8": np.uint8,
    "BOOL": np.bool_,
}
_NP2DT = {np.dtype(v).str: k for k, v in DTYPES.items()}


class FormatError(ValueError):
    pass


def _dtype_name(a):
    key = a.dtype.newbyteorder("<").str if a.dtype.byteorder == ">" else a.dtype.str
    if key not in _NP2DT:
        raise FormatError("unsupported dtype %s" % a.dtype)
    return _NP2DT[key]


def _as_numpy(t):
    if hasattr(t, "detach"):  # torch tensor
        t = t.detach().cpu().numpy()
    return np.ascontiguousarray(np.asarray(t))


def save(path, tensors, metadata=None, data_checksum=False):
    """tensors: ordered mapping name -> array; written in the given order. data_checksum: record
    the SHA-256 of the data blob as metadata vkpose.data_sha256 (`vkpose info --verify`)."""
    entries = {}
    blobs = []
    off = 0
    for name, t in tensors.items():
        a = _as_numpy(t)
        if a.dtype.byteorder == ">":
            a = a.astype(a.dtype.newbyteorder("<"))
        b = a.tobytes()
        pad = (-off) % ALIGN
        if pad:
            blobs.append(b"\0" * pad)
            off += pad
        entries[name] = {"dtype": _dtype_name(a), "shape": list(a.shape),
                         "data_offsets": [off, off + len(b)]}
        blobs.append(b)
        off += len(b)
    header = {}
    if data_checksum:
        metadata = dict(metadata or {})
        metadata["vkpose.data_sha256"] = hashlib.sha256(b"".join(blobs)).hexdigest()
    if metadata:
        for k, v in metadata.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise FormatError("metadata must map str -> str (%r)" % (k,))
        header["__metadata__"] = dict(metadata)
    header.update(entries)
    hb = json.dumps(header, separators=(",", ":")).encode("utf-8")
    hb += b" " * ((-(8 + len(hb))) % ALIGN)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(hb)))
        f.write(hb)
        for b in blobs:
            f.write(b)


def read_header(buf, path="<buffer>"):
    if len(buf) < 8:
        raise FormatError("%s: file too short for a header (%d bytes)" % (path, len(buf)))
    (hl,) = struct.unpack("<Q", buf[:8])
    if hl > len(buf) - 8:
        raise FormatError("%s: header length %d exceeds file size %d" % (path, hl, len(buf)))
    try:
        header = json.loads(bytes(buf[8:8 + hl]).decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise FormatError("%s: header is not valid JSON (%s)" % (path, e))
    if not isinstance(header, dict):
        raise FormatError("%s: header is not a JSON object" % path)
    return header, 8 + hl


def load(path, check_alignment=True):
    """Return (tensors: dict name -> numpy array (copy), metadata: dict)."""
    with open(path, "rb") as f:
        buf = f.read()
    header, start = read_header(buf, path)
    meta = header.pop("__metadata__", {}) or {}
    blob_len = len(buf) - start
    if check_alignment and start % ALIGN:
        raise FormatError("%s: data start %d not %d-byte aligned" % (path, start, ALIGN))
    spans = []
    out = {}
    for name, e in header.items():
        try:
            dt = DTYPES[e["dtype"]]
            shape = tuple(int(s) for s in e["shape"])
            b, en = (int(x) for x in e["data_offsets"])
        except (KeyError, TypeError, ValueError):
            raise FormatError("%s: tensor %s: malformed header entry %r" % (path, name, e))
        n = int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize
        if en - b != n or b < 0:
            raise FormatError("%s: tensor %s: byte range [%d,%d) does not match dtype %s shape %s"
                              % (path, name, b, en, e["dtype"], list(shape)))
        if en > blob_len:
            raise FormatError("%s: tensor %s: byte range [%d,%d) outside the data blob (%d bytes); truncated file?"
                              % (path, name, b, en, blob_len))
        if check_alignment and b % ALIGN:
            raise FormatError("%s: tensor %s: offset %d not %d-byte aligned" % (path, name, b, ALIGN))
        spans.append((b, en, name))
        out[name] = np.frombuffer(buf, dtype=np.dtype(dt).newbyteorder("<"), count=n // np.dtype(dt).itemsize,
                                  offset=start + b).reshape(shape).copy()
    spans.sort()
    for (b0, e0, n0), (b1, e1, n1) in zip(spans, spans[1:]):
        if b1 < e0:
            raise FormatError("%s: tensors %s and %s overlap" % (path, n0, n1))
    return out, meta


def tensor_order(path):
    """Names in file (offset) order."""
    with open(path, "rb") as f:
        buf = f.read()
    header, _ = read_header(buf, path)
    header.pop("__metadata__", None)
    return [k for k, _ in sorted(header.items(), key=lambda kv: kv[1]["data_offsets"][0])]
