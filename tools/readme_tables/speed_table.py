#!/usr/bin/python3
"""README's speed table from the output of `vkpose bench`, one row per run (standard library only).

    vkpose bench --model examples/ape/model.vkpw --depth examples/ape/depth.png --camera examples/ape/camera.json > ape.txt
    tools/readme_tables/speed_table.py "ape.txt=the bundled example" [more runs] [--info info.txt] [--note TEXT] > table.md

A row: the frame and its points, start-up (estimator created; first frame, which compiles the
pipelines), a frame one after another and overlapped (seconds and frames/s) and, for a run with
--compare-pytorch, the reference's forward pass and the ratio. One
line under the table names the host and date.
"""
import argparse
import re
import sys

import host_line

HEAD = r"^(?P<device>.+), (?P<size>\d+x\d+), (?P<points>\d+) points, (?P<frames>\d+) frames per run:$"
STARTUP = r"start-up: estimator created in (?P<create>[\d.]+) ms .*?, first frame (?P<first>[\d.]+) ms"
SERIAL = r"one frame after another: (?P<fps>[\d.]+) frames/s \((?P<ms>[\d.]+) ms per frame"
OVERLAP = r"overlapped .*?: (?P<fps>[\d.]+) frames/s \((?P<ms>[\d.]+) ms per frame"
PYTORCH = r"PyTorch forward pass: (?P<ms>[\d.]+) ms"
RATIO = r"ratio \(vkpose / PyTorch\): (?P<ratio>[\d.]+)"


def search(pattern, text, what, required=True):
    m = re.search(pattern, text, re.M)
    if not m and required:
        raise ValueError(f"no {what} line in the `vkpose bench` output")
    return m


def parse(text):
    """The figures of one `vkpose bench` output, as a dict of strings and floats."""
    head = search(HEAD, text, "'<device>, WxH, N points, K frames per run:'")
    start, serial = search(STARTUP, text, "'start-up:'"), search(SERIAL, text, "'one frame after another:'")
    overlap = search(OVERLAP, text, "'overlapped'")
    torch, ratio = search(PYTORCH, text, "", False), search(RATIO, text, "", False)
    return {"device": head["device"], "size": head["size"], "points": int(head["points"]),
            "frames": int(head["frames"]), "create_ms": float(start["create"]), "first_ms": float(start["first"]),
            "serial_ms": float(serial["ms"]), "serial_fps": float(serial["fps"]), "overlap_ms": float(overlap["ms"]),
            "overlap_fps": float(overlap["fps"]),
            "pytorch_ms": float(torch["ms"]) if torch else None, "ratio": float(ratio["ratio"]) if ratio else None}


def seconds(ms):
    return f"{ms / 1000:.2f} s"


def table(rows, host):
    compare = any(r["ratio"] is not None for _, r in rows)
    head = ["run", "frame, points", "estimator created", "first frame", "one frame after another",
            "overlapped"] + (["PyTorch forward", "vkpose / PyTorch"] if compare else [])
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for label, r in rows:
        cells = [label, f"{r['size']}, {r['points']:,}", seconds(r["create_ms"]), seconds(r["first_ms"]),
                 f"{seconds(r['serial_ms'])} ({r['serial_fps']:.2g}/s)", f"{seconds(r['overlap_ms'])} ({r['overlap_fps']:.2g}/s)"]
        if compare:
            cells += [seconds(r["pytorch_ms"]) if r["pytorch_ms"] else "-", f"{r['ratio']:.2f}" if r["ratio"] else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    unnamed = sorted({r["device"] for _, r in rows if r["device"] not in host})  # no --info given
    return "\n".join(lines) + f"\n\n{host}" + (f" Device: {', '.join(unnamed)}." if unnamed else "") + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", metavar="FILE[=LABEL]", help="what `vkpose bench` printed, and the row's name")
    host_line.add_arguments(p)
    a = p.parse_args()
    rows = []
    for run in a.runs:
        path, _, label = run.partition("=")
        try:
            with open(path, encoding="utf-8") as f:
                rows.append((label or path, parse(f.read())))
        except (OSError, ValueError) as e:
            sys.exit(f"speed_table.py: {path}: {e}")
    sys.stdout.write(table(rows, host_line.from_arguments(a, "vkpose bench")))


if __name__ == "__main__":
    main()
