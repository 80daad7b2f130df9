"""Surface samples (surface.<class_index>.points / .normals), input_camera, and re-annotating a
converted .vkpw. The meshes are built here (cube, tetrahedron, two rectangles) and checked with an
independent brute-force point-triangle distance."""
import contextlib
import hashlib
import io
import json
import os
import struct
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from weights_converter import testdata
from weights_converter.conversion import convert
from weights_converter.conversion import surface as S
from weights_converter import vkpw
from weights_converter.reference import config as C

CKPT = os.path.join(testdata.TINY, "model.pth.tar")
APE = os.path.join(testdata.REPO, "examples", "ape", "model.vkpw")
DRILLER_D = 0.26147                               # tiny converts with --object driller: meshes span ~0.26 m


def write_ply(path, verts, faces, binary=False):
    verts = np.asarray(verts, np.float64)
    head = ("ply\nformat %s 1.0\ncomment test mesh\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
            % ("binary_little_endian" if binary else "ascii", len(verts), len(faces)))
    with open(path, "wb") as f:
        f.write(head.encode("ascii"))
        if binary:
            for v in verts:
                f.write(struct.pack("<3f", *v))
            for t in faces:
                f.write(struct.pack("<B%di" % len(t), len(t), *t))
        else:
            for v in verts:
                f.write(("%r %r %r\n" % tuple(float(x) for x in v)).encode())
            for t in faces:
                f.write(("%d %s\n" % (len(t), " ".join(str(int(i)) for i in t))).encode())
    return path


def cube(side):
    """Closed cube centred at 0, triangles wound counter-clockwise seen from outside."""
    h = side / 2.0
    v = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])   # index = 4x + 2y + z
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for a, b, c, d in quads:
        f += [(a, b, c), (a, c, d)]
    return v, np.array(f)


def tetra():
    v = np.array([[0.0, 0.0, 0.0], [200.0, 0.0, 0.0], [0.0, 180.0, 0.0], [30.0, 40.0, 150.0]])
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    return v, f


def point_triangle_distance(p, a, b, c):
    """Distance of each point p [N,3] to the triangle abc (brute force, independent of surface.py):
    the distance to the plane where the projection lies inside, else to the nearest edge."""
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n)
    d_plane = (p - a) @ n
    q = p - d_plane[:, None] * n
    inside = np.ones(len(p), bool)
    for u, w in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(w - u, q - u) @ n) >= 0
    best = np.where(inside, np.abs(d_plane), np.inf)
    for u, w in ((a, b), (b, c), (c, a)):
        t = np.clip(((p - u) @ (w - u)) / ((w - u) @ (w - u)), 0, 1)
        best = np.minimum(best, np.linalg.norm(p - (u + t[:, None] * (w - u)), axis=1))
    return best


def mesh_distance(p, verts, faces):
    p = np.asarray(p, np.float64)
    return np.min([point_triangle_distance(p, *verts[f]) for f in faces], axis=0)


class SurfaceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        d = cls.tmp.name
        side = DRILLER_D / np.sqrt(3) * 1000.0           # mm, bounding-box diagonal = the driller's diameter
        cls.cube_v, cls.cube_f = cube(side)
        cls.cube = write_ply(os.path.join(d, "cube.ply"), cls.cube_v, cls.cube_f)
        cls.tet_v, cls.tet_f = tetra()
        cls.tet = write_ply(os.path.join(d, "tetra.ply"), cls.tet_v, cls.tet_f, binary=True)
        cls.plain = cls.out("plain.vkpw")
        convert.convert(CKPT, cls.plain, "tiny", "driller")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    @classmethod
    def out(cls, name):
        return os.path.join(cls.tmp.name, name)

    def conv(self, name, **kw):
        p = self.out(name)
        convert.convert(CKPT, p, "tiny", "driller", **kw)
        return (p,) + vkpw.load(p)

    # ---- sampling -------------------------------------------------------------------------------
    def test_points_on_mesh(self):
        _, T, meta = self.conv("tet.vkpw", mesh=self.tet, surface_points=500)
        p, n = T["surface.1.points"], T["surface.1.normals"]
        self.assertEqual((p.dtype, p.shape, n.dtype, n.shape), (np.float32, (500, 3), np.float32, (500, 3)))
        self.assertLess(mesh_distance(p, self.tet_v * 1e-3, self.tet_f).max(), 1e-6)   # metres
        self.assertEqual(json.loads(meta["vkpose.surface"])["points"], 500)
        # every face is hit (areas are comparable) and each normal is its face's
        v = self.tet_v * 1e-3
        for f in self.tet_f:
            on = point_triangle_distance(p.astype(np.float64), *v[f]) < 1e-6
            self.assertGreater(on.sum(), 20)
            nf = np.cross(v[f[1]] - v[f[0]], v[f[2]] - v[f[0]])
            np.testing.assert_allclose(n[on], np.broadcast_to(nf / np.linalg.norm(nf), n[on].shape), atol=1e-6)

    def test_cube_normals_unit_outward(self):
        _, T, meta = self.conv("cube.vkpw", mesh=self.cube)
        p, n = T["surface.1.points"].astype(np.float64), T["surface.1.normals"].astype(np.float64)
        self.assertEqual(p.shape, (3000, 3))                      # the default
        self.assertLess(np.abs(np.linalg.norm(n, axis=1) - 1).max(), 1e-6)
        h = DRILLER_D / np.sqrt(3) / 2
        # on a cube face the normal is the axis where |coordinate| = h, pointing away from the centre
        ax = np.abs(n).argmax(1)
        np.testing.assert_allclose(np.abs(n).max(1), 1.0, atol=1e-6)
        np.testing.assert_allclose(p[np.arange(len(p)), ax] * np.sign(n[np.arange(len(p)), ax]), h, atol=1e-6)
        self.assertTrue(((p * n).sum(1) > 0).all())
        self.assertLess(np.abs(p).max(), h + 1e-6)
        self.assertEqual(json.loads(meta["vkpose.surface"]),
                         {"points": 3000, "source": "cube.ply", "unit": "m", "mesh_unit": "mm", "normals": "face",
                          "sampling": "area-uniform", "seed": 0, "files": {"1": "cube.ply"}})

    def test_area_uniform(self):
        # two rectangles with areas 1:3 (metres); M points, count on the small one ~ Binomial(M, 1/4):
        # sd = sqrt(M/4 * 3/4); accept 4 sd (two-sided probability 6e-5; the seed makes it fixed anyway)
        v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [5, 0, 0], [5, 1, 0], [2, 1, 0]], float)
        f = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
        m = 20000
        p, n = S.sample_surface(v, f, m, seed=3)
        k = int((p[:, 0] < 1.5).sum())
        sd = np.sqrt(m * 0.25 * 0.75)
        self.assertLess(abs(k - m / 4), 4 * sd, k)
        # within a triangle: the 4 midpoint sub-triangles (each 1/4 of the area) get ~1/4 each
        t = np.array([[0, 0, 0], [3, 0, 0], [0.5, 2, 0]], float)
        q, _ = S.sample_surface(t, np.array([[0, 1, 2]]), m, seed=4)
        bary = np.linalg.solve(np.array([[t[1, 0] - t[0, 0], t[2, 0] - t[0, 0]], [t[1, 1] - t[0, 1], t[2, 1] - t[0, 1]]]),
                               (q[:, :2] - t[0, :2]).T).T                          # (l1, l2), l0 = 1 - l1 - l2
        l = np.column_stack([1 - bary.sum(1), bary])
        region = np.where(l.max(1) > 0.5, l.argmax(1), 3)                          # corner i, or the middle
        for r in range(4):
            self.assertLess(abs((region == r).sum() - m / 4), 4 * sd, r)
        # a zero-area face is never drawn
        v2 = np.vstack([v[:4], [[9, 9, 9], [9, 9, 9]]])
        p2, _ = S.sample_surface(v2, np.array([[0, 1, 2], [4, 5, 0], [0, 2, 3]]), 1000)
        self.assertLess(np.abs(p2).max(), 1.0 + 1e-6)

    def test_deterministic(self):
        a = self.conv("det_a.vkpw", mesh=self.cube)[0]
        b = self.conv("det_b.vkpw", mesh=self.cube)[0]
        with open(a, "rb") as fa, open(b, "rb") as fb:
            self.assertEqual(fa.read(), fb.read())
        _, T2, _ = self.conv("det_seed.vkpw", mesh=self.cube, surface_seed=1)
        self.assertFalse(np.array_equal(vkpw.load(a)[0]["surface.1.points"], T2["surface.1.points"]))

    def test_fp16_keeps_surface_f32(self):
        _, T, meta = self.conv("half.vkpw", mesh=self.cube, fp16=True)
        _, T32, _ = self.conv("full.vkpw", mesh=self.cube)
        self.assertEqual(meta["vkpose.dtype"], "F16")
        for k in ("surface.1.points", "surface.1.normals"):
            self.assertEqual(T[k].dtype, np.float32, k)
            self.assertEqual(T[k].tobytes(), T32[k].tobytes(), k)
        self.assertEqual(T["rgbd_seg_layer.0.conv.weight"].dtype, np.float16)

    def test_checksum_covers_surface(self):
        p, T, meta = self.conv("sum.vkpw", mesh=self.cube)
        with open(p, "rb") as f:
            buf = f.read()
        (hl,) = struct.unpack("<Q", buf[:8])
        self.assertEqual(meta["vkpose.data_sha256"], hashlib.sha256(buf[8 + hl:]).hexdigest())
        self.assertEqual(vkpw.tensor_order(p)[-2:], ["surface.1.points", "surface.1.normals"])

    def test_mesh_unit(self):
        metres = write_ply(self.out("cube_m.ply"), self.cube_v * 1e-3, self.cube_f)
        with self.assertRaisesRegex(convert.ConversionError, "mesh-unit"):
            self.conv("unit_bad.vkpw", mesh=metres)                   # read as mm: 1000x too small
        _, T, meta = self.conv("unit_m.vkpw", mesh=metres, mesh_unit="m")
        _, Tmm, _ = self.conv("unit_mm.vkpw", mesh=self.cube)
        np.testing.assert_allclose(T["surface.1.points"], Tmm["surface.1.points"], atol=1e-7)
        self.assertEqual(json.loads(meta["vkpose.surface"])["mesh_unit"], "m")

    def test_bad_meshes(self):
        v, f = self.cube_v, self.cube_f
        bad = {
            "no_faces": (v, np.zeros((0, 3), int)),
            "nan": (np.vstack([v[:-1], [[np.nan, 0, 0]]]), f),
            "degenerate": (np.array([[0, 0, 0], [100, 0, 0], [200, 0, 0], [300, 0, 0]], float),
                           np.array([[0, 1, 2], [1, 2, 3]])),
            "index": (v, np.vstack([f, [[0, 1, 8]]])),
        }
        for name, (vv, ff) in bad.items():
            path = write_ply(self.out(name + ".ply"), vv, ff)
            with self.assertRaises(convert.ConversionError, msg=name) as cm:
                self.conv(name + ".vkpw", mesh=path)
            self.assertIn(name + ".ply", str(cm.exception))
        with open(self.out("notply.ply"), "w") as fh:
            fh.write("solid x\n")
        for kw, pat in ((dict(mesh=self.out("notply.ply")), "not a PLY"),
                        (dict(mesh=self.out("missing.ply")), "no such"),
                        (dict(mesh=self.cube, surface_points=63), r"\[64, 65536\]"),
                        (dict(mesh=self.cube, surface_points=65537), r"\[64, 65536\]"),
                        (dict(mesh=self.cube, mesh_dir=self.tmp.name), "not both")):
            with self.assertRaisesRegex(convert.ConversionError, pat):
                self.conv("bad.vkpw", **kw)

    def test_mesh_dir(self):
        objs, _ = convert.objects_metadata(C.get_config("ycb"))
        d = os.path.join(self.tmp.name, "models")
        os.makedirs(d, exist_ok=True)
        for o in objs[:2]:
            cv, cf = cube(o["diameter"] / np.sqrt(3) * 1000.0)
            write_ply(os.path.join(d, "obj_%06d.ply" % o["id"]), cv, cf)
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            T, meta = convert.surface_tensors(objs, mesh_dir=d, points=64)
        self.assertEqual(list(T), ["surface.1.points", "surface.1.normals", "surface.2.points", "surface.2.normals"])
        self.assertIn("19 object(s)", err.getvalue())
        self.assertIn("061_foam_brick (id 21)", err.getvalue())
        self.assertEqual(meta["files"], {"1": "obj_000001.ply", "2": "obj_000002.ply"})
        with self.assertRaisesRegex(convert.ConversionError, "--mesh-dir"):
            convert.surface_tensors(objs, mesh=self.cube)
        with self.assertRaisesRegex(convert.ConversionError, "none of the objects"):
            convert.surface_tensors(objs, mesh_dir=os.path.join(self.tmp.name))

    # ---- input_camera ---------------------------------------------------------------------------
    def test_input_camera(self):
        for name in C.CONFIGS:
            cfg = C.get_config(name)
            cam = convert.check_input_camera(cfg["input_camera"], cfg)
            self.assertEqual(list(cam), list(convert.CAMERA_KEYS), name)
            self.assertIsInstance(cam["frame_width"], int)
            self.assertEqual(cam["window"], name == "small", name)
        self.assertEqual(C.get_config("small")["input_camera"],
                         {"fx": 572.4114, "fy": 573.57043, "cx": 325.2611, "cy": 242.04899,
                          "frame_width": 640, "frame_height": 480, "window": True})
        _, _, meta = self.conv("cam_default.vkpw")
        self.assertEqual(json.loads(meta["vkpose.config"])["input_camera"], C.get_config("tiny")["input_camera"])
        _, _, meta = self.conv("cam_cli.vkpw", input_camera="600,601,300.5,200.25,640x480,window")
        self.assertEqual(json.loads(meta["vkpose.config"])["input_camera"],
                         {"fx": 600.0, "fy": 601.0, "cx": 300.5, "cy": 200.25, "frame_width": 640,
                          "frame_height": 480, "window": True})
        for spec, pat in (("0,600,80,60,160x120", "positive"), ("600,-1,80,60,160x120", "positive"),
                          ("600,600,80,60,100x120", "at least"), ("600,600,80,60,160x120,window", "larger"),
                          ("600,600,80,60,640x480", "whole-frame"), ("600,600,80,60", "expected"),
                          ("600,600,80,60,160x120,win", "expected"), ("600,600,nan,60,160x120", "finite")):
            with self.assertRaisesRegex(convert.ConversionError, pat, msg=spec):
                self.conv("cam_bad.vkpw", input_camera=spec)

    def test_config_json_without_camera(self):
        cfg = C.get_config("tiny")
        del cfg["input_camera"]
        j = self.out("nocam.json")
        with open(j, "w") as f:
            json.dump(cfg, f)
        p = self.out("nocam.vkpw")
        convert.convert(CKPT, p, j, "driller")
        self.assertNotIn("input_camera", json.loads(vkpw.load(p)[1]["vkpose.config"]))
        cfg["input_camera"] = dict(C.get_config("tiny")["input_camera"], frame_width=160.0)
        with open(j, "w") as f:
            json.dump(cfg, f)
        with self.assertRaisesRegex(convert.ConversionError, "frame_width.*integer"):
            convert.convert(CKPT, p, j, "driller")
        cfg["input_camera"] = dict(C.get_config("tiny")["input_camera"], skew=0)
        with open(j, "w") as f:
            json.dump(cfg, f)
        with self.assertRaisesRegex(convert.ConversionError, "exactly the fields"):
            convert.convert(CKPT, p, j, "driller")

    # ---- re-annotation --------------------------------------------------------------------------
    def blob(self, path):
        with open(path, "rb") as f:
            buf = f.read()
        (hl,) = struct.unpack("<Q", buf[:8])
        hdr = json.loads(buf[8:8 + hl])
        return buf[8 + hl:], hdr

    def test_reannotate(self):
        src_fp16 = self.out("re_src16.vkpw")
        convert.convert(CKPT, src_fp16, "tiny", "driller", fp16=True)
        for src in (self.plain, src_fp16):
            T0, m0 = vkpw.load(src)
            b0, h0 = self.blob(src)
            dst = self.out("re_dst.vkpw")
            m1 = convert.reannotate(src, dst, mesh=self.cube, input_camera="500,500,70,50,160x120")
            T1, _ = vkpw.load(dst)
            b1, h1 = self.blob(dst)
            for k in T0:                                          # every network tensor byte-identical
                self.assertEqual(h1[k], h0[k], k)
                self.assertEqual(b1[slice(*h1[k]["data_offsets"])], b0[slice(*h0[k]["data_offsets"])], k)
                self.assertEqual(T1[k].dtype, T0[k].dtype, k)
            self.assertEqual(b1[:len(b0)], b0)
            self.assertEqual(sorted(set(T1) - set(T0)), ["surface.1.normals", "surface.1.points"])
            self.assertEqual(T1["surface.1.points"].dtype, np.float32)
            self.assertEqual(m1["vkpose.data_sha256"], hashlib.sha256(b1).hexdigest())
            self.assertNotEqual(m1["vkpose.data_sha256"], m0["vkpose.data_sha256"])
            for k in m0:
                if k not in ("vkpose.config", "vkpose.data_sha256"):
                    self.assertEqual(m1[k], m0[k], k)
            c0, c1 = json.loads(m0["vkpose.config"]), json.loads(m1["vkpose.config"])
            self.assertEqual(c1["input_camera"]["fx"], 500.0)
            self.assertEqual({k: v for k, v in c1.items() if k != "input_camera"},
                             {k: v for k, v in c0.items() if k != "input_camera"})
        # again without a mesh: the surface is kept, the camera comes from --config's entry
        dst2 = self.out("re_dst2.vkpw")
        m2 = convert.reannotate(dst, dst2, config="tiny")
        T2, _ = vkpw.load(dst2)
        self.assertEqual(T2["surface.1.points"].tobytes(), T1["surface.1.points"].tobytes())
        self.assertEqual(m2["vkpose.surface"], m1["vkpose.surface"])
        self.assertEqual(json.loads(m2["vkpose.config"])["input_camera"], C.get_config("tiny")["input_camera"])
        # a mesh replaces the old surface
        m3 = convert.reannotate(dst2, self.out("re_dst3.vkpw"), mesh=self.tet, surface_points=64)
        T3, _ = vkpw.load(self.out("re_dst3.vkpw"))
        self.assertEqual(T3["surface.1.points"].shape, (64, 3))
        self.assertEqual(json.loads(m3["vkpose.surface"])["source"], "tetra.ply")
        with self.assertRaisesRegex(convert.ConversionError, "differs from config 'small'"):
            convert.reannotate(self.plain, self.out("x.vkpw"), config="small")
        with self.assertRaisesRegex(convert.ConversionError, "not a converted"):
            convert.reannotate(os.path.join(testdata.TINY, "golden.safetensors"), self.out("x.vkpw"))

    def test_reannotate_cli(self):
        out = self.out("cli_re.vkpw")
        cmd = [sys.executable, testdata.script("conversion/convert.py"), self.plain, "-o", out]
        r = subprocess.run(cmd + ["--mesh", self.cube, "--surface-points", "64"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(vkpw.load(out)[0]["surface.1.points"].shape, (64, 3))
        r = subprocess.run(cmd + ["--fp16"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--fp16 cannot apply", r.stderr)

    def test_bundled_example(self):
        T, meta = vkpw.load(APE)
        cfg = json.loads(meta["vkpose.config"])
        self.assertEqual(cfg["name"], "small")
        self.assertEqual(cfg["input_camera"], C.get_config("small")["input_camera"])
        self.assertEqual(json.loads(meta["vkpose.surface"])["source"], "obj_000001.ply")
        p, n = T["surface.1.points"], T["surface.1.normals"]
        self.assertEqual((p.shape, p.dtype, n.shape, n.dtype), ((3000, 3), np.float32, (3000, 3), np.float32))
        self.assertLess(np.abs(np.linalg.norm(n.astype(np.float64), axis=1) - 1).max(), 1e-6)
        self.assertLess(np.abs(p).max(), 0.05)                    # metres: the ape spans ~0.1 m
        b, _ = self.blob(APE)
        self.assertEqual(meta["vkpose.data_sha256"], hashlib.sha256(b).hexdigest())


if __name__ == "__main__":
    unittest.main()
