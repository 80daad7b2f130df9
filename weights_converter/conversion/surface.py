"""An object's sampled surface for a .vkpw: PLY reading and area-uniform point sampling.

    load_ply(path)                     -> (vertices [V,3] float64, faces [F,3] int64)
    sample_surface(v_m, faces, m, seed) -> (points [m,3] float32, normals [m,3] float32)

Points are drawn uniformly by triangle area: a triangle with probability area / total, then a
uniform point in it (the square-root barycentric rule). Each point's normal is its triangle's
unit normal (b - a) x (c - a) / |...|: the mesh's winding decides which side is outside; a
PLY's vertex normals are not used. The generator is numpy's RandomState seeded with
[seed, class index], so the same mesh and seed give the same bytes on every run and machine.
Errors are ValueError (convert.py reports them as ConversionError).
"""
import os

import numpy as np

MIN_POINTS, MAX_POINTS = 64, 65536

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _header(f, path):
    if f.readline().strip() != b"ply":
        raise ValueError("%s: not a PLY file (no 'ply' magic line)" % path)
    fmt = None
    elements = []                       # [name, count, [(prop name, dtype) | (name, (count dtype, item dtype))]]
    while True:
        raw = f.readline()
        if not raw:
            raise ValueError("%s: PLY header has no end_header" % path)
        words = raw.decode("ascii", "replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "end_header":
            break
        if words[0] == "format":
            fmt = words[1] if len(words) > 1 else None
        elif words[0] == "element" and len(words) == 3:
            elements.append([words[1], int(words[2]), []])
        elif words[0] == "property" and elements:
            try:
                if words[1] == "list":
                    elements[-1][2].append((words[4], (_PLY_TYPES[words[2]], _PLY_TYPES[words[3]])))
                else:
                    elements[-1][2].append((words[2], _PLY_TYPES[words[1]]))
            except (IndexError, KeyError):
                raise ValueError("%s: unsupported PLY property line %r" % (path, raw.strip()))
        else:
            raise ValueError("%s: malformed PLY header line %r" % (path, raw.strip()))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise ValueError("%s: unsupported PLY format %r" % (path, fmt))
    return fmt, elements


def _fan(polys, path):
    """Polygons (lists of vertex indices) -> triangles [F,3] (fan from the first vertex)."""
    tris = []
    for p in polys:
        if len(p) < 3:
            raise ValueError("%s: a face with %d vertices" % (path, len(p)))
        for i in range(1, len(p) - 1):
            tris.append((p[0], p[i], p[i + 1]))
    return np.array(tris, dtype=np.int64).reshape(-1, 3)


def load_ply(path):
    """ASCII or binary PLY -> (vertices [V,3] float64 in the file's unit, faces [F,3] int64).
    Polygons are fan-triangulated; other elements and properties are skipped."""
    if not os.path.isfile(path):
        raise ValueError("%s: no such mesh file" % path)
    with open(path, "rb") as f:
        fmt, elements = _header(f, path)
        body = f.read()
    verts = faces = None
    if fmt == "ascii":
        lines = body.split(b"\n")
        pos = 0
        for name, count, props in elements:
            rows = lines[pos:pos + count]
            pos += count
            if len(rows) < count:
                raise ValueError("%s: truncated PLY (%s: %d of %d rows)" % (path, name, len(rows), count))
            if name == "vertex":
                names = [p[0] for p in props]
                if any(isinstance(p[1], tuple) for p in props) or not {"x", "y", "z"} <= set(names):
                    raise ValueError("%s: vertex element needs scalar x, y, z properties" % path)
                cols = [names.index(c) for c in "xyz"]
                try:
                    verts = np.array([[float(r.split()[c]) for c in cols] for r in rows], dtype=np.float64)
                except (ValueError, IndexError):
                    raise ValueError("%s: malformed vertex row" % path)
                verts = verts.reshape(-1, 3)
            elif name == "face":
                if not props or not isinstance(props[0][1], tuple):
                    raise ValueError("%s: face element must start with a vertex index list" % path)
                polys = []
                try:
                    for r in rows:
                        w = r.split()
                        n = int(w[0])
                        if len(w) < 1 + n:
                            raise ValueError
                        polys.append([int(x) for x in w[1:1 + n]])
                except ValueError:
                    raise ValueError("%s: malformed face row" % path)
                faces = _fan(polys, path)
    else:
        e = "<" if fmt == "binary_little_endian" else ">"
        off = 0
        for name, count, props in elements:
            if all(not isinstance(t, tuple) for _, t in props):
                dt = np.dtype([(n, e + t) for n, t in props])
                if off + dt.itemsize * count > len(body):
                    raise ValueError("%s: truncated PLY (%s)" % (path, name))
                arr = np.frombuffer(body, dtype=dt, count=count, offset=off)
                off += dt.itemsize * count
                if name == "vertex":
                    if not {"x", "y", "z"} <= set(dt.names):
                        raise ValueError("%s: vertex element needs x, y, z properties" % path)
                    verts = np.stack([arr[c].astype(np.float64) for c in "xyz"], 1)
                continue
            if name != "face" or len(props) != 1:
                raise ValueError("%s: binary PLY element %r with list properties is not supported "
                                 "(only a face element holding just its index list)" % (path, name))
            ct, it = (np.dtype(e + t) for t in props[0][1])
            tri_dt = np.dtype([("n", ct), ("i", it, (3,))])
            if off + tri_dt.itemsize * count <= len(body):          # the common case: all triangles
                arr = np.frombuffer(body, dtype=tri_dt, count=count, offset=off)
                if (arr["n"] == 3).all():
                    faces = arr["i"].astype(np.int64)
                    off += tri_dt.itemsize * count
                    continue
            polys = []
            for _ in range(count):
                if off + ct.itemsize > len(body):
                    raise ValueError("%s: truncated PLY (face)" % path)
                n = int(np.frombuffer(body, ct, 1, off)[0])
                off += ct.itemsize
                if off + n * it.itemsize > len(body):
                    raise ValueError("%s: truncated PLY (face)" % path)
                polys.append(np.frombuffer(body, it, n, off).astype(np.int64).tolist())
                off += n * it.itemsize
            faces = _fan(polys, path)
    if verts is None or len(verts) == 0:
        raise ValueError("%s: the mesh has no vertices" % path)
    if faces is None or len(faces) == 0:
        raise ValueError("%s: the mesh has no faces (a point cloud cannot be sampled by area)" % path)
    return verts, faces


def check_mesh(verts, faces, path="<mesh>"):
    """-> (triangles [F,3,3] float64, doubled areas [F], unit normals [F,3] (0 where degenerate))."""
    verts = np.asarray(verts, np.float64)
    faces = np.asarray(faces, np.int64)
    if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) == 0:
        raise ValueError("%s: vertices must be [V,3], got %s" % (path, list(verts.shape)))
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ValueError("%s: the mesh has no faces" % path)
    if not np.isfinite(verts).all():
        raise ValueError("%s: non-finite (NaN/Inf) vertex coordinates" % path)
    if faces.min() < 0 or faces.max() >= len(verts):
        raise ValueError("%s: face vertex index out of range [0, %d)" % (path, len(verts)))
    tri = verts[faces]
    cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    a2 = np.sqrt((cr * cr).sum(1))
    ext = float(np.ptp(verts, 0).max())
    # a face is degenerate when its area is below 1e-12 of the squared extent (collinear up to
    # round-off); the mesh is when the total area is
    good = a2 > 1e-12 * ext * ext
    if not good.any() or not np.isfinite(a2.sum()):
        raise ValueError("%s: degenerate mesh: total surface area %.3g (every face has zero area)"
                         % (path, 0.5 * a2[good].sum()))
    a2 = np.where(good, a2, 0.0)
    n = np.zeros_like(cr)
    n[good] = cr[good] / a2[good, None]
    return tri, a2, n


def sample_surface(verts_m, faces, m, seed=0, path="<mesh>"):
    """m points uniformly by area on the mesh (vertices in metres) and their faces' unit normals,
    both float32 [m,3]. seed: an int or a sequence of ints (RandomState)."""
    if not (MIN_POINTS <= int(m) <= MAX_POINTS):
        raise ValueError("surface points must be in [%d, %d], got %d" % (MIN_POINTS, MAX_POINTS, m))
    tri, a2, n = check_mesh(verts_m, faces, path)
    rng = np.random.RandomState(seed)
    cdf = np.cumsum(a2)
    u = rng.random_sample(m) * cdf[-1]
    fi = np.minimum(np.searchsorted(cdf, u, side="right"), len(cdf) - 1)   # zero-area faces are never drawn
    r = rng.random_sample((m, 2))
    s = np.sqrt(r[:, 0:1])
    t = tri[fi]
    p = (1.0 - s) * t[:, 0] + (s * (1.0 - r[:, 1:2])) * t[:, 1] + (s * r[:, 1:2]) * t[:, 2]
    return np.ascontiguousarray(p, np.float32), np.ascontiguousarray(n[fi], np.float32)


def signed_volume(verts, faces):
    """Signed volume of the mesh (> 0 for a closed mesh wound counter-clockwise seen from outside)."""
    t = np.asarray(verts, np.float64)[np.asarray(faces)]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def bbox_extent(verts):
    """(largest side, diagonal) of the axis-aligned box: a mesh's diameter lies between them."""
    d = np.ptp(np.asarray(verts, np.float64), 0)
    return float(d.max()), float(np.sqrt((d * d).sum()))
