#!/usr/bin/env python3
"""Compares two `vkpose estimate` outputs (one JSON document, or one JSON object per line for a
stream of frames) object by object: the same keys and strings, every pose within 1 mm and 0.5
degrees (R: 3x3 rotation, t: metres), other numbers within 1 % (or 1e-6).
usage: compare_poses.py A.json B.json [--mm 1] [--deg 0.5]"""
import argparse, json, math, sys


def load(path):
    text = open(path).read()
    try:
        return [json.loads(text)]
    except json.JSONDecodeError:
        return [json.loads(line) for line in text.splitlines() if line.strip()]


def angle_deg(ra, rb):  # angle of ra^T rb: |ra - rb|_F = 2 sqrt(2) sin(angle / 2), exact near 0
    f = math.sqrt(sum((ra[k][i] - rb[k][i]) ** 2 for i in range(3) for k in range(3)))
    return math.degrees(2 * math.asin(min(1.0, f / (2 * math.sqrt(2)))))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a"), ap.add_argument("b")
    ap.add_argument("--mm", type=float, default=1.0), ap.add_argument("--deg", type=float, default=0.5)
    args = ap.parse_args()
    errors, poses = [], 0

    def walk(a, b, where):
        nonlocal poses
        if isinstance(a, dict) and isinstance(b, dict):
            if a.keys() != b.keys():
                errors.append(f"{where}: keys {sorted(a)} != {sorted(b)}")
                return
            if "R" in a and "t" in a and a["R"] is not None and b["R"] is not None:
                poses += 1
                deg = angle_deg(a["R"], b["R"])
                mm = 1000 * math.dist(a["t"], b["t"])
                print(f"{where}: rotation differs by {deg:.6f} deg, translation by {mm:.6f} mm")
                if deg > args.deg or mm > args.mm:
                    errors.append(f"{where}: pose differs by {deg:.4f} deg, {mm:.4f} mm "
                                  f"(allowed {args.deg} deg, {args.mm} mm)")
            for k in a:
                if k not in ("R", "t"):
                    walk(a[k], b[k], f"{where}.{k}")
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                errors.append(f"{where}: {len(a)} != {len(b)} entries")
                return
            for i, (x, y) in enumerate(zip(a, b)):
                name = x.get("name", i) if isinstance(x, dict) else i
                walk(x, y, f"{where}[{name}]")
        elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or a is None:
            if a != b:
                errors.append(f"{where}: {a!r} != {b!r}")
        elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
            if not math.isclose(a, b, rel_tol=1e-2, abs_tol=1e-6):
                errors.append(f"{where}: {a} != {b}")
        elif a != b:
            errors.append(f"{where}: {a!r} != {b!r}")

    da, db = load(args.a), load(args.b)
    if len(da) != len(db):
        errors.append(f"{len(da)} frames != {len(db)} frames")
    for i, (x, y) in enumerate(zip(da, db)):
        walk(x, y, f"frame {i}")
    for e in errors:
        print("FAIL:", e)
    if not errors and poses == 0:
        print("FAIL: no pose to compare")
        return 1
    print(f"{poses} poses compared" + ("" if errors else ", all within tolerance"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
