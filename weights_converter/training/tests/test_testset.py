"""make_testset.py and synth.py's streams: whole LineMod frames, frames without the target and
negatives.json, disjoint and deterministic streams, test frames unchanged by the sensor-model
refactor, and train.py's validation frames identical to `make_testset.py --stream validation`."""
import hashlib
import json
import os
import tempfile
import unittest

import numpy as np

from weights_converter.training import make_testset
from weights_converter.training import synth
from weights_converter.training import validation
from weights_converter.reference import config as C
from weights_converter.reference import preprocess as PP
from weights_converter.reference import render as R

APE = R.LM_OBJ["ape"]
# sha256 (first 16 hex digits) of depth + label bytes of synth.scene(1, i, TEST, ape, 160, 120),
# i = 0, 1, 2, as rendered before the sensor model was split off (the frames of the published
# held-out accuracy figures)
TEST_FRAMES = ["597a531dadc8ed9b", "59318560e25201f2", "2ff5e36918192357"]


def frame_digest(depth, label):
    return hashlib.sha256(depth.tobytes() + label.tobytes()).hexdigest()[:16]


class WholeFrameTest(unittest.TestCase):
    """3 whole 640x480 frames of the validation stream and 2 negatives."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = cls.tmp.name
        cls.log = []
        make_testset.build("ape", C.get_config("small"), 3, 1, cls.out, stream=synth.VALIDATION,
                           frame_size=(640, 480), negatives=2, log=cls.log.append)
        cls.scene_dir = os.path.join(cls.out, "test", "000001")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def read(self, name):
        with open(os.path.join(self.scene_dir, name)) as f:
            return json.load(f)

    def test_whole_linemod_frames(self):
        cams = self.read("scene_camera.json")
        self.assertEqual(sorted(cams, key=int), [str(i) for i in range(5)])
        fx, fy, cx, cy = synth.LINEMOD_K
        for im in range(5):
            depth = R.load_png_u16(os.path.join(self.scene_dir, "depth", "%06d.png" % im))
            self.assertEqual(depth.shape, (480, 640))
            self.assertGreater((depth > 0).mean(), 0.2)
            self.assertEqual(cams[str(im)]["cam_K"], [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
        self.assertEqual(len(self.log), 1)

    def test_target_in_positives_only(self):
        for _, _, label, scene in make_testset.heldout_frames(1, synth.VALIDATION, 3, APE, 640, 480, 0.2):
            self.assertGreater((label == APE).sum(), 100)
            self.assertEqual(scene["objects"][0]["obj_id"], APE)
        for _, label, scene in make_testset.negative_frames(1, synth.VALIDATION, 2, APE, 640, 480):
            self.assertEqual((label == APE).sum(), 0)
            self.assertGreater((label > 0).sum(), 100)         # the distractors are there
        gt = self.read("scene_gt.json")
        self.assertTrue(all(gt[str(im)][0]["obj_id"] == APE for im in range(3)))
        self.assertTrue(all(e["obj_id"] != APE for im in (3, 4) for e in gt[str(im)]))
        info = self.read("scene_gt_info.json")
        self.assertTrue(all(len(info[k]) == len(gt[k]) for k in gt))

    def test_bop_targets_and_negatives_json(self):
        with open(os.path.join(self.out, "test_targets_bop19.json")) as f:
            self.assertEqual(json.load(f), [{"im_id": i, "inst_count": 1, "obj_id": APE, "scene_id": 1}
                                            for i in range(3)])
        with open(os.path.join(self.out, "negatives.json")) as f:
            self.assertEqual(json.load(f), {"scene_id": 1, "im_ids": [3, 4], "obj_id": APE})

    def test_streams_differ(self):
        poses = [synth.draw(1, 0, s, APE, 640, 480)[0]["objects"][0]["t_mm"]
                 for s in (synth.TRAIN, synth.VALIDATION, synth.TEST)]
        negative = synth.draw(1, 0, synth.VALIDATION, APE, 640, 480, negative=True)[0]["objects"][0]["t_mm"]
        for i, a in enumerate(poses + [negative]):
            for b in (poses + [negative])[i + 1:]:
                self.assertGreater(np.abs(a - b).max(), 1.0)

    def test_deterministic(self):
        for negative in (False, True):
            a = synth.scene(1, 2, synth.VALIDATION, APE, 640, 480, negative)
            b = synth.scene(1, 2, synth.VALIDATION, APE, 640, 480, negative)
            self.assertTrue(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]))


class StreamIdentityTest(unittest.TestCase):
    def test_test_stream_frames_unchanged(self):
        self.assertEqual([frame_digest(*synth.scene(1, i, synth.TEST, APE, 160, 120)[:2]) for i in range(3)],
                         TEST_FRAMES)

    def test_frame_is_sensor_model_of_clean_render(self):
        scene, rng = synth.draw(1, 4, synth.VALIDATION, APE, 160, 120)
        clean, label = synth.clean_render(scene, 160, 120)
        depth, label2, _ = synth.scene(1, 4, synth.VALIDATION, APE, 160, 120)
        self.assertTrue(np.array_equal(synth.sensor_model(clean, rng), depth))
        self.assertTrue(np.array_equal(label, label2))

    def test_validation_frames_are_make_testsets(self):
        cfg = C.get_config("tiny")
        with tempfile.TemporaryDirectory() as out:
            make_testset.build("ape", cfg, 2, 5, out, stream=synth.VALIDATION, log=lambda *_: None)
            frames = validation.validation_frames(lambda fn, jobs: map(fn, jobs), cfg, 5, APE, 2)
            draws = [d for d, *_ in make_testset.heldout_frames(5, synth.VALIDATION, 2, APE, 160, 120, 0.2)]
            sd = os.path.join(out, "test", "000001")
            with open(os.path.join(sd, "scene_camera.json")) as f:
                cams = json.load(f)
            with open(os.path.join(sd, "scene_gt.json")) as f:
                gts = json.load(f)
            for im, (frame, draw) in enumerate(zip(frames, draws)):
                depth = R.load_png_u16(os.path.join(sd, "depth", "%06d.png" % im))
                k = cams[str(im)]["cam_K"]
                pre = PP.preprocess(depth, (k[0], k[4], k[2], k[5]), cfg, seed=draw)
                self.assertTrue(np.array_equal(frame["nrm_angles"], pre["nrm_angles_u8"].transpose(2, 0, 1)))
                self.assertTrue(np.array_equal(frame["cld_angle_nrm"], pre["cld_angle_nrm"][0]))
                gt = gts[str(im)][0]
                self.assertTrue(np.allclose(frame["R"].reshape(-1), gt["cam_R_m2c"], atol=1e-6))
                self.assertTrue(np.allclose(frame["t_m"] * 1000, gt["cam_t_m2c"], atol=1e-3))


if __name__ == "__main__":
    unittest.main()
