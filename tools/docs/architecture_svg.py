#!/usr/bin/python3
"""docs/architecture.svg from tools/docs/architecture.txt (standard library only).

    python3 tools/docs/architecture_svg.py [tools/docs/architecture.txt] > docs/architecture.svg

Left: the layers, each depending only on those below it. Right: the data flow of one frame,
boxes coloured by where the step runs. The output depends on the text alone (no date, no
randomness), so a test can compare the committed SVG with a fresh one.
"""
import os
import sys
from xml.sax.saxutils import escape

FILL = {"cpu": "#dbe9f6", "gpu": "#fde3c8", "cpu+gpu": "#e8e0f3", "data": "#ffffff"}
LEGEND = [("cpu", "CPU"), ("gpu", "GPU (Vulkan compute)"), ("cpu+gpu", "CPU and GPU"), ("data", "data")]
FONT = 'font-family="DejaVu Sans, Arial, sans-serif"'
STEP_H, STEP_GAP, LAYER_H, LAYER_GAP = 30, 16, 54, 22
LAYER_X, LAYER_W, FLOW_X, FLOW_W = 20, 440, 500, 470


def parse(lines):
    """([(name, what)], [flow items]) where a flow item is ('step', where, text),
    ('pair', (where, text), (where, text)), ('begin', text) or ('end',)."""
    layers, flow = [], []
    for number, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        word, _, rest = line.partition(" ")

        def placed(part):  # "WHERE | TEXT"
            where, bar, label = part.partition(" | ")
            if not bar or where not in FILL:
                raise ValueError(f"line {number}: '{part}' is not WHERE | TEXT with WHERE one of {', '.join(FILL)}")
            return where, label

        if word == "layer":
            name, _, what = rest.partition(" | ")
            layers.append((name, what))
        elif word == "step":
            flow.append(("step", *placed(rest)))
        elif word == "pair":
            left, _, right = rest.partition(" || ")
            flow.append(("pair", placed(left), placed(right)))
        elif word == "begin":
            flow.append(("begin", rest))
        elif word == "end":
            flow.append(("end",))
        else:
            raise ValueError(f"line {number}: unknown kind '{word}' (layer, step, pair, begin, end)")
    return layers, flow


def text(x, y, s, size=12, anchor="middle", weight="normal"):
    return (f'<text x="{x}" y="{y}" {FONT} font-size="{size}" text-anchor="{anchor}" '
            f'font-weight="{weight}">{escape(s)}</text>')


def box(x, y, w, h, fill, dashed=False):
    dash = ' stroke-dasharray="6 4" fill="none"' if dashed else f' fill="{fill}"'
    return f'<rect x="{x}" y="{y}" width="{w}" height="{h}" rx="5" stroke="#444"{dash}/>'


def arrow(x1, y1, x2, y2):
    return f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="#444" marker-end="url(#arrow)"/>'


def layer_panel(layers, top):
    out = [text(LAYER_X + LAYER_W / 2, top, "Layers (arrows: depends on)", 14, weight="bold")]
    y = top + 16
    for i, (name, what) in enumerate(layers):
        out.append(box(LAYER_X, y, LAYER_W, LAYER_H, "#f4f4f4"))
        out.append(text(LAYER_X + LAYER_W / 2, y + 21, name, 13, weight="bold"))
        out.append(text(LAYER_X + LAYER_W / 2, y + 40, what, 10))
        if i + 1 < len(layers):
            out.append(arrow(LAYER_X + LAYER_W / 2, y + LAYER_H, LAYER_X + LAYER_W / 2, y + LAYER_H + LAYER_GAP - 2))
        y += LAYER_H + LAYER_GAP
    y += 10
    for i, (where, label) in enumerate(LEGEND):
        out.append(box(LAYER_X, y + 22 * i, 18, 14, FILL[where]))
        out.append(text(LAYER_X + 26, y + 22 * i + 12, label, 11, anchor="start"))
    return out, y + 22 * len(LEGEND)


def flow_panel(flow, top):
    out = [text(FLOW_X + FLOW_W / 2, top, "One frame", 14, weight="bold")]
    y, centre, loop_top, half = top + 16, FLOW_X + FLOW_W / 2, None, (FLOW_W - 10) / 2
    bottoms = []  # where the arrows into the next box start: one x per incoming arrow

    def connect(targets):
        for x_from, y_from in bottoms:
            for x_to in targets:
                out.append(arrow(x_from, y_from, x_to, y - 2))

    for item in flow:
        kind = item[0]
        if kind == "begin":
            loop_top, loop_label = y, item[1]
            y += 18
            continue
        if kind == "end":
            out.append(box(FLOW_X - 8, loop_top - 4, FLOW_W + 16, y - loop_top + 2, "", dashed=True))
            out.append(text(FLOW_X + FLOW_W + 4, loop_top + 10, loop_label, 10, anchor="end"))
            y += 8
            continue
        if kind == "step":
            connect([centre])
            out.append(box(FLOW_X, y, FLOW_W, STEP_H, FILL[item[1]]))
            out.append(text(centre, y + 20, item[2]))
            bottoms = [(centre, y + STEP_H)]
        else:
            xs = [FLOW_X + half / 2, FLOW_X + FLOW_W - half / 2]
            connect(xs)
            for (where, label), x in zip(item[1:], xs):
                out.append(box(x - half / 2, y, half, STEP_H, FILL[where]))
                out.append(text(x, y + 20, label, 11))
            bottoms = [(x, y + STEP_H) for x in xs]
        y += STEP_H + STEP_GAP
    return out, y


def svg(layers, flow):
    top = 24
    left, left_bottom = layer_panel(layers, top)
    right, right_bottom = flow_panel(flow, top)
    width, height = FLOW_X + FLOW_W + 20, int(max(left_bottom, right_bottom)) + 10
    head = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}">',
            "<!-- Generated by tools/docs/architecture_svg.py from tools/docs/architecture.txt: edit those, not this. -->",
            '<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" '
            'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="#444"/></marker></defs>',
            f'<rect width="{width}" height="{height}" fill="#ffffff"/>']
    return "\n".join(head + left + right + ["</svg>"]) + "\n"


def main():
    source = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "architecture.txt")
    try:
        with open(source, encoding="utf-8") as f:
            layers, flow = parse(f.readlines())
    except (OSError, ValueError) as e:
        sys.exit(f"architecture_svg.py: {source}: {e}")
    sys.stdout.write(svg(layers, flow))


if __name__ == "__main__":
    main()
