#!/usr/bin/python3
"""Render a held-out BOP-format test set of one LineMod object (weights_converter/README.md).

    make_testset.py --object ape --config small --frames 120 --seed 1 --out DIR
                    [--stream test|validation|train] [--frame WxH] [--negatives K] [--min-visib 0.2]

Scenes come from synth.py's test stream (never drawn in training), so their poses, distractors
and sensor effects are disjoint from every training frame. `--stream validation` draws the
validation stream, the one train.py scores its checkpoints on (so the test stream stays unseen
by every choice made in training). `--stream train` draws the training stream instead: with the
training seed those are the scenes the network was trained on (their poses and layouts; the
sensor effects are another draw, as each training epoch's are), which tells underfitting (bad
there too) from overfitting (good there, bad on the test stream); never an accuracy figure.

`--frame WxH` is the frame size, a window of the 640x480 LineMod camera (default: the config's
img_w x img_h, the network's input); `--frame 640x480` renders whole LineMod frames, the target
anywhere in view. Frames where less than --min-visib of the target is visible are skipped (the
next draw is taken). `--negatives K` appends K frames of the same generator with the target
removed (distractors, occluders, floor and sensor effects kept; drawn from seeds of their own).

DIR receives test/000001/{depth/, scene_camera.json, scene_gt.json, scene_gt_info.json} (target
first, then the distractors; a negative frame lists only its distractors),
test_targets_bop19.json (the frames with the target), models_eval/ (the LM-O evaluation model
and models_info.json) and, with --negatives, negatives.json:
`{"scene_id": 1, "im_ids": [...], "obj_id": <target>}`, the frames where the target is absent
(not a BOP file: BOP targets have no zero-count entries; `vkpose eval` reads it to count false
positives). Ready for `vkpose eval --model M --bop DIR`. The same arguments give the same files.
"""
import argparse
import json
import os
import shutil
import sys

import numpy as np

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter.training import synth  # noqa: E402
from weights_converter.reference import config as C  # noqa: E402
from weights_converter.reference import render as R  # noqa: E402


STREAMS = {"train": synth.TRAIN, "test": synth.TEST, "validation": synth.VALIDATION}


def visible_fractions(scene, label, width, height):
    """Per object: visible pixels in the scene / pixels of the object rendered alone."""
    return [visible_fraction(scene, label, width, height, k) for k in range(len(scene["objects"]))]


def visible_fraction(scene, label, width, height, k):
    """Visible pixels of object k in the scene / its pixels rendered alone."""
    o = scene["objects"][k]
    _, alone, _ = R.render_scene(scene["K"], height, width, [o], floor=False, dropout=0.0)
    n = int((alone == o["obj_id"]).sum())
    # other instances of the same mesh share the id; count only this object's own pixels
    return float(((label == o["obj_id"]) & (alone == o["obj_id"])).sum()) / n if n else 0.0


def heldout_draw(seed, stream, draw, target, width, height, min_visib):
    """Frame `draw` of the stream, (depth, label, scene), or None when less than min_visib of the
    target is visible (make_testset skips it)."""
    depth, label, scene = synth.scene(seed, draw, stream, target, width, height)
    if visible_fraction(scene, label, width, height, 0) < min_visib:
        return None
    return depth, label, scene


def heldout_frames(seed, stream, frames, target, width, height, min_visib):
    """The first `frames` accepted draws of the stream: [(draw, depth, label, scene)]."""
    out, draw = [], 0
    while len(out) < frames:
        f = heldout_draw(seed, stream, draw, target, width, height, min_visib)
        if f is not None:
            out.append((draw,) + f)
        draw += 1
    return out


def negative_frames(seed, stream, count, target, width, height):
    """`count` frames of the stream's generator without the target: [(depth, label, scene)]."""
    return [synth.scene(seed, j, stream, target, width, height, negative=True) for j in range(count)]


def gt_entry(o):
    return {"cam_R_m2c": [float(x) for x in o["R"].reshape(-1)], "cam_t_m2c": [float(x) for x in o["t_mm"]],
            "obj_id": int(o["obj_id"])}


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)


def write_scene(out, frames, width, height):
    """test/000001/ of DIR from [(depth, label, scene)], image ids 0, 1, ... in that order."""
    sd = os.path.join(out, "test", "000001")
    os.makedirs(os.path.join(sd, "depth"), exist_ok=True)
    gts, cams, infos = {}, {}, {}
    for im, (depth, label, scene) in enumerate(frames):
        R.save_png_u16(os.path.join(sd, "depth", "%06d.png" % im), depth)
        fx, fy, cx, cy = scene["K"]
        cams[str(im)] = {"cam_K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], "depth_scale": 1.0}
        gts[str(im)] = [gt_entry(o) for o in scene["objects"]]
        infos[str(im)] = [{"visib_fract": v} for v in visible_fractions(scene, label, width, height)]
    write_json(os.path.join(sd, "scene_gt.json"), gts)
    write_json(os.path.join(sd, "scene_camera.json"), cams)
    write_json(os.path.join(sd, "scene_gt_info.json"), infos)
    return infos


def write_models(out, target):
    """models_eval/ of DIR: the target's evaluation mesh and its models_info.json entry."""
    models = os.path.join(out, "models_eval")
    os.makedirs(models, exist_ok=True)
    src = R.data_path("lmo", "models_eval")
    with open(os.path.join(src, "models_info.json")) as f:
        info = json.load(f)
    write_json(os.path.join(models, "models_info.json"), {str(target): info[str(target)]})
    shutil.copyfile(os.path.join(src, "obj_%06d.ply" % target), os.path.join(models, "obj_%06d.ply" % target))


def build(object_name, cfg, frames, seed, out, min_visib=0.2, log=print, stream=synth.TEST, frame_size=None,
          negatives=0):
    """Write the test set of `frames` positive and `negatives` negative frames to DIR `out`.
    frame_size: (width, height), default the config's image size."""
    target = R.LM_OBJ[object_name]
    W, H = frame_size or (cfg["img_w"], cfg["img_h"])
    pos = heldout_frames(seed, stream, frames, target, W, H, min_visib)
    neg = negative_frames(seed, stream, negatives, target, W, H)
    infos = write_scene(out, [f[1:] for f in pos] + neg, W, H)
    write_json(os.path.join(out, "test_targets_bop19.json"),
               [{"im_id": im, "inst_count": 1, "obj_id": target, "scene_id": 1} for im in range(frames)])
    if negatives:
        write_json(os.path.join(out, "negatives.json"),
                   {"scene_id": 1, "im_ids": list(range(frames, frames + negatives)), "obj_id": target})
    write_models(out, target)
    v = np.array([infos[str(i)][0]["visib_fract"] for i in range(frames)])
    draws = pos[-1][0] + 1 if pos else 0
    log("wrote %d frames %dx%d (%d draws) + %d without the target to %s; target visible fraction: "
        "median %.2f, %d frames below 0.5" % (frames, W, H, draws, negatives, out,
                                              np.median(v) if frames else 0.0, int((v < 0.5).sum())))


def frame_size(text):
    """'WxH' -> (W, H), a window of the 640x480 LineMod camera."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError("expected WxH, e.g. 640x480, got %r" % text)
    if not (16 <= w <= synth.FULL_W and 16 <= h <= synth.FULL_H):
        raise argparse.ArgumentTypeError("%s is not a window of the %dx%d LineMod camera" % (text, synth.FULL_W,
                                                                                             synth.FULL_H))
    return w, h


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--object", default="ape")
    ap.add_argument("--config", default="small", help="its img_w x img_h is the default frame size")
    ap.add_argument("--frames", type=int, default=120, help="frames with the target")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--min-visib", type=float, default=0.2)
    ap.add_argument("--out", required=True)
    ap.add_argument("--stream", choices=sorted(STREAMS), default="test",
                    help="synth.py seed stream (validation: train.py's checkpoint choice; train: scenes of a "
                         "training run with that seed, to check the fit)")
    ap.add_argument("--frame", type=frame_size, default=None,
                    help="WxH window of the LineMod camera (default: the config's; 640x480: whole frames)")
    ap.add_argument("--negatives", type=int, default=0, help="frames without the target, listed in negatives.json")
    a = ap.parse_args(argv)
    if a.object not in R.LM_OBJ:
        print("make_testset.py: error: unknown LineMod object %r" % a.object, file=sys.stderr)
        return 2
    build(a.object, C.get_config(a.config), a.frames, a.seed, a.out, a.min_visib, stream=STREAMS[a.stream],
          frame_size=a.frame, negatives=a.negatives)
    return 0


if __name__ == "__main__":
    sys.exit(main())
