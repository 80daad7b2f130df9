#!/usr/bin/python3
"""docs/architecture.svg is what tools/docs/architecture_svg.py makes from its text source, and
the generator refuses a source line it does not know.

    /usr/bin/python3 tools/docs/test_architecture_svg.py
"""
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import architecture_svg  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))


class ArchitectureSvg(unittest.TestCase):
    def test_committed_svg_is_the_generators_output(self):
        with open(os.path.join(HERE, "architecture.txt"), encoding="utf-8") as f:
            layers, flow = architecture_svg.parse(f.readlines())
        with open(os.path.join(ROOT, "docs", "architecture.svg"), encoding="utf-8") as f:
            committed = f.read()
        self.assertEqual(committed, architecture_svg.svg(layers, flow),
                         "run: python3 tools/docs/architecture_svg.py > docs/architecture.svg")

    def test_every_layer_and_step_is_drawn(self):
        layers, flow = architecture_svg.parse(["layer core/ | base", "step cpu | ICP", "pair gpu | a || cpu | b"])
        svg = architecture_svg.svg(layers, flow)
        for label in ("core/", "ICP", ">a<", ">b<"):
            self.assertIn(label, svg)

    def test_refuses_an_unknown_kind_or_place(self):
        with self.assertRaisesRegex(ValueError, "line 1: unknown kind 'stpe'"):
            architecture_svg.parse(["stpe cpu | x"])
        with self.assertRaisesRegex(ValueError, "line 2: 'tpu | y' is not WHERE | TEXT"):
            architecture_svg.parse(["step cpu | x", "step tpu | y"])
        with self.assertRaisesRegex(ValueError, "line 1: 'b' is not WHERE | TEXT"):
            architecture_svg.parse(["pair gpu | a || b"])


if __name__ == "__main__":
    unittest.main()
