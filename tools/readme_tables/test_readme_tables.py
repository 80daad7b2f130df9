#!/usr/bin/python3
"""The README table scripts: they parse recorded `vkpose eval` / `bench` output, refuse output
that lacks a figure, and README.md holds the tables they make from tools/readme_tables/runs/.

    /usr/bin/python3 tools/readme_tables/test_readme_tables.py
"""
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import accuracy_table  # noqa: E402
import host_line  # noqa: E402
import readme_tables  # noqa: E402
import speed_table  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))


def run(name):
    with open(os.path.join(HERE, "runs", name), encoding="utf-8") as f:
        return f.read()


class AccuracyTable(unittest.TestCase):
    def test_reads_every_step_the_false_positives_and_the_time(self):
        r = accuracy_table.parse(run("ape_eval.txt"))
        self.assertEqual(set(r["steps"]), {"network", "refined", "verified"})
        self.assertEqual(r["steps"]["verified"][0], 92.5)
        self.assertEqual(r["negatives"], (0, 60))
        self.assertGreater(r["ms"][1], r["ms"][0])

    def test_refuses_output_without_a_step(self):
        text = run("ape_eval.txt").replace("\nrefined ", "\nrefind ")
        with self.assertRaisesRegex(ValueError, "'refined'"):
            accuracy_table.parse(text)

    def test_refuses_output_without_the_time(self):
        with self.assertRaisesRegex(ValueError, "time per frame"):
            accuracy_table.parse(run("ape_eval.txt").replace("time per frame", "time"))


class SpeedTable(unittest.TestCase):
    def test_reads_start_up_and_both_frame_rates(self):
        r = speed_table.parse(run("ape_bench.txt"))
        self.assertEqual((r["size"], r["points"]), ("640x480", 1024))
        self.assertAlmostEqual(r["serial_fps"] * r["serial_ms"], 1000, delta=2)
        self.assertIsNone(r["ratio"])

    def test_a_comparison_with_pytorch_adds_its_columns(self):
        text = run("ape_bench.txt") + ("vkpose whole frame (depth to poses, one frame after another): 10.0 ms; "
                                       "PyTorch forward pass: 20.0 ms (mean of 19.0 before and 21.0 after)\n"
                                       "ratio (vkpose / PyTorch): 0.500\n")
        r = speed_table.parse(text)
        self.assertEqual((r["pytorch_ms"], r["ratio"]), (20.0, 0.5))
        self.assertIn("| 0.02 s | 0.50 |", speed_table.table([("x", r)], "host."))

    def test_refuses_output_without_a_frame_rate(self):
        with self.assertRaisesRegex(ValueError, "one frame after another"):
            speed_table.parse(run("ape_bench.txt").replace("one frame after another", "serial"))


class HostLine(unittest.TestCase):
    def test_names_the_device_driver_date_and_note(self):
        line = host_line.host_line("vkpose eval", "a CPU", run("info.txt"), "2026-01-02", "loaded")
        self.assertEqual(line, "Measured by `vkpose eval` on a CPU; llvmpipe (LLVM 15.0.6, 256 bits) (CPU), "
                               "driver llvmpipe Mesa 22.3.6 (LLVM 15.0.6), 2026-01-02; loaded.")


class Readme(unittest.TestCase):
    def test_holds_the_tables_of_the_recorded_runs(self):
        accuracy, speed = readme_tables.tables()
        with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
            readme = f.read()
        self.assertIn(accuracy, readme)
        self.assertIn(speed, readme)


if __name__ == "__main__":
    unittest.main()
