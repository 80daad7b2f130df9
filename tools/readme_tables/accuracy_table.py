#!/usr/bin/python3
"""README's accuracy table from the output of `vkpose eval` (standard library only).

    vkpose eval --model M --bop DIR --negatives DIR/negatives.json > eval.txt
    tools/readme_tables/accuracy_table.py eval.txt [--info info.txt] [--note TEXT] > table.md

Prints the step table (the network alone, + ICP, the estimator's result), the false-positive
count and, in one line under them, the time per frame with the host and date.
"""
import argparse
import re
import sys

import host_line

STEPS = {  # `vkpose eval` step name -> the README's row label (src/api/include/vkpose/bop.h)
    "network": "the network alone (on the first proposal's window)",
    "refined": "+ ICP of its pose",
    "verified": "+ hypotheses, all windows, verification (the result)",
}
NUMBER = r"(-?[\d.]+|inf)"


def parse(text):
    """{'steps': {name: (add_s %, auc, rot deg, trans mm)}, 'negatives': (fp, n) or None, 'ms': (mean, max)}."""
    steps = {}
    for name in STEPS:
        m = re.search(rf"^{name}\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}\s+{NUMBER}\s*$", text, re.M)
        if not m:
            raise ValueError(f"no '{name}' row in the step table of the `vkpose eval` output")
        steps[name] = tuple(float(v) for v in m.groups())
    fp = re.search(r"^false positives: (\d+) of (\d+) frames", text, re.M)
    ms = re.search(r"^time per frame: mean ([\d.]+) ms, max ([\d.]+) ms", text, re.M)
    if not ms:
        raise ValueError("no 'time per frame' line in the `vkpose eval` output")
    return {"steps": steps, "negatives": (int(fp.group(1)), int(fp.group(2))) if fp else None,
            "ms": (float(ms.group(1)), float(ms.group(2)))}


def table(run, host):
    rows = ["| step | ADD(S) < 0.1 d | AUC | median rotation error | median translation error |",
            "| --- | --- | --- | --- | --- |"]
    for name, label in STEPS.items():
        add_s, auc, rot, trans = run["steps"][name]
        share = f"**{add_s:.1f} %**" if name == "verified" else f"{add_s:.1f} %"
        rows.append(f"| {label} | {share} | {auc:.1f} | {rot:.1f}° | {trans:.1f} mm |")
    lines = rows + [""]
    if run["negatives"]:
        fp, n = run["negatives"]
        lines += [f"False positives: **{fp} of {n}** frames without the object ({100.0 * fp / n:.1f} %).", ""]
    mean, peak = run["ms"]
    lines.append(f"Time per frame {mean:.0f} ms mean, {peak:.0f} ms at most. {host}")
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("eval_output", help="what `vkpose eval` printed ('-': stdin)")
    host_line.add_arguments(p)
    a = p.parse_args()
    text = sys.stdin.read() if a.eval_output == "-" else open(a.eval_output, encoding="utf-8").read()
    try:
        run = parse(text)
    except ValueError as e:
        sys.exit(f"accuracy_table.py: {a.eval_output}: {e}")
    sys.stdout.write(table(run, host_line.from_arguments(a, "vkpose eval")))


if __name__ == "__main__":
    main()
