"""The reference model's state_dict has exactly the official keys, order, shapes, dtypes."""
import unittest

from weights_converter import testdata
from weights_converter.reference import config as C
from weights_converter.reference import model as M


class KeyListTest(unittest.TestCase):
    def check(self, name, params):
        ref = testdata.official_key_list(name)
        m = M.SwinDePose(name)
        sd = m.state_dict()
        got = [(k, list(v.shape), str(v.dtype).replace("torch.", "")) for k, v in sd.items()]
        self.assertEqual(len(got), 481)
        self.assertEqual([k for k, _, _ in got], [k for k, _, _ in ref], "key names / order differ")
        for (k, s, d), (k2, s2, d2) in zip(got, ref):
            self.assertEqual((s, d), (s2, d2), k)
        self.assertEqual(M.count_parameters(m), params)

    def test_lm(self):
        self.check("lm", 37960145)

    def test_ycb(self):
        self.check("ycb", 37962725)

    def test_tiny_same_topology(self):
        lm = M.SwinDePose("lm").state_dict()
        tiny = M.SwinDePose("tiny").state_dict()
        # same keys except the 4 extra stage-2 blocks of Swin-T (tiny depths are 2,2,2,2)
        lm_keys = [k for k in lm if not any(k.startswith("swin_ffb.stages.2.blocks.%d." % b) for b in (2, 3, 4, 5))]
        self.assertEqual(lm_keys, list(tiny.keys()))

    def test_relative_position_index(self):
        for ws in (3, 7):
            self.assertTrue((M.rel_position_index(ws) == M.rel_position_index_closed_form(ws)).all())

    def test_config_helpers(self):
        cfg = C.get_config("lm")
        self.assertEqual(C.decoder_dims(cfg), [(768, 256), (384, 128), (192, 64), (128, 64)])
        self.assertEqual(C.level_sizes(cfg), [19200, 4800, 1200, 300, 75])
        with self.assertRaises(KeyError):
            C.get_config("nope")


if __name__ == "__main__":
    unittest.main()
