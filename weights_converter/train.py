#!/usr/bin/python3
"""Train SwinDePose (reference/model.py) from scratch on rendered depth of a LineMod object.

    train.py --config small --object ape --out DIR [--steps 7000] [--batch 4] [--lr 5e-4]
             [--frames 3500] [--seed 0] [--workers 2] [--threads 1] [--ckpt-every 300] [--stop-at S]

Frames come from synth.py (random scenes of the LM-O meshes with sensor effects) through the
project's preprocessing (reference/preprocess.py) and are cached in DIR/cache by background
processes while training consumes them in order (first epoch) or in a seeded shuffle (later
epochs). Losses are the official ones (losses.py). DIR/<object>.pth.tar is an official-format
checkpoint (model_state, epoch, it, best_prec, optimizer_state, amp), rewritten every
--ckpt-every seconds and at the end (or at --stop-at); the same command again resumes from it.
DIR/config.json is the configuration for `convert.py --config`. The same seed gives the same
frames, batches and initial weights. Uses CUDA when available.
"""
import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import time
import types

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")     # OpenBLAS threads on top of torch's oversubscribe

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import losses  # noqa: E402
import train_data  # noqa: E402
from reference import config as C  # noqa: E402
from reference import model as M  # noqa: E402
from reference import render as R  # noqa: E402


def load_config(spec):
    if spec.endswith(".json"):
        with open(spec) as f:
            return C.get_config(json.load(f))
    return C.get_config(spec)


def _pointwise(self, x):
    w = self.weight.view(self.weight.shape[0], -1)
    if hasattr(self, "input_scale"):
        w = w * self.input_scale
    y = torch.matmul(w, x.reshape(x.shape[0], x.shape[1], -1))
    if self.bias is not None:
        y = y + self.bias[:, None]
    return y.view(x.shape[0], w.shape[0], *x.shape[2:])


def fast_pointwise_convs(model):
    """Compute the 1x1 convolutions as matrix products (same result; single-threaded PyTorch
    1.13 otherwise runs them through its slow im2col path, 3x slower in training)."""
    for m in model.modules():
        if isinstance(m, (nn.Conv1d, nn.Conv2d)) and m.groups == 1 and \
                all(k == 1 for k in m.kernel_size) and all(s == 1 for s in m.stride) and \
                all(p == 0 for p in m.padding):
            m.forward = types.MethodType(_pointwise, m)


def input_layers(model):
    """The layers that read raw inputs of very different magnitudes: RandLA's fc0 (xyz in metres,
    the angle image's 0-255 values, unit normals) and each level's local spatial encoding
    (neighbour distance and offsets of ~1-10 cm beside absolute coordinates of ~1 m)."""
    return [model.rndla_pre_stages.conv] + [b.lfa.mlp1.conv for b in model.rndla_ds_stages]


def balance_inputs(model, batch):
    """Give every input channel of input_layers() a power-of-two scale s with s * std near 1.

    The trained weight is W' = W * s (per input channel), which is what the checkpoint holds, so
    the network is unchanged; only Adam, which moves every weight by about the learning rate
    whatever its input's magnitude, now learns the small geometric inputs as fast as the large
    ones (unscaled, fc0's angle channels outweigh xyz 250x and the encodings' offsets are 20x
    smaller than the coordinates beside them). Powers of two make W <-> W' exact on resume.
    The scales come from one batch in eval mode (no running statistic changes); these layers'
    inputs depend on no weight, so a resumed run computes the same scales. The layers run as
    matrix products (_pointwise), which apply the scale, whether or not fast_pointwise_convs ran."""
    layers = input_layers(model)
    stds = {}
    hooks = [m.register_forward_pre_hook(
        lambda m, inp: stds.__setitem__(m, inp[0].transpose(0, 1).reshape(inp[0].shape[1], -1).std(1)))
        for m in layers]
    was_training = model.training
    model.eval()
    with torch.no_grad():
        model(batch)
    model.train(was_training)
    for h in hooks:
        h.remove()
    for m in layers:
        s = torch.exp2(-torch.round(torch.log2(stds[m].clamp_min(1e-6))))
        m.register_buffer("input_scale", s[None], persistent=False)
        m.forward = types.MethodType(_pointwise, m)


def _fold_input_scales(model, state, fold):
    """`state` with fold(weight, scale) applied to the weight of every balanced layer."""
    state = dict(state)
    for name, m in model.named_modules():
        if hasattr(m, "input_scale"):
            w = state[name + ".weight"]
            state[name + ".weight"] = fold(w, m.input_scale.to(w.device).view(1, -1, *([1] * (w.dim() - 2))))
    return state


def effective_state(model):
    """state_dict() with the input scales folded into the weights: the official checkpoint."""
    return _fold_input_scales(model, {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
                              lambda w, s: w * s)


def load_effective_state(model, state):
    """Inverse of effective_state (exact: the scales are powers of two)."""
    model.load_state_dict(_fold_input_scales(model, state, lambda w, s: w / s))


def frame_order(seed, step, batch, n_frames):
    """Cache indices of the batch of `step`: epoch 0 in order, later epochs a seeded shuffle."""
    out = []
    for j in range(step * batch, (step + 1) * batch):
        e, p = divmod(j, n_frames)
        out.append(p if e == 0 else int(np.random.RandomState([seed, e]).permutation(n_frames)[p]))
    return out


def learning_rate(step, steps, peak):
    """Linear warm-up over 2 % of the steps, then cosine decay to 1 % of the peak."""
    warm = max(1, steps // 50)
    if step < warm:
        return peak * (step + 1) / warm
    return peak * (0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * (step - warm) / max(1, steps - warm))))


def wait_for(path, workers):
    while not os.path.exists(path):
        if not any(w.is_alive() for w in workers):
            raise RuntimeError("the frame generators stopped before writing %s" % path)
        time.sleep(0.1)


def save(path, model, opt, step, epoch, loss):
    state = {"model_state": effective_state(model),
             "epoch": epoch, "it": step, "best_prec": loss, "optimizer_state": opt.state_dict(), "amp": None}
    torch.save(state, path + ".partial")
    os.replace(path + ".partial", path)


def progress(step, steps, ema, sec):
    n = 24 * step // steps
    eta = sec * (steps - step)
    return "\rstep %d/%d [%s%s] loss %.4f (seg %.4f kp %.4f ctr %.4f) %.2f s/step eta %d:%02d " % (
        step, steps, "#" * n, "." * (24 - n), ema["all"], ema["seg"], ema["kp"], ema["ctr"], sec,
        eta // 3600, eta % 3600 // 60)


def train(a, log=sys.stderr):
    """Run (or resume) the training of argparse namespace `a`; returns this run's step losses."""
    cfg = load_config(a.config)
    if a.object not in R.LM_OBJ:
        raise ValueError("unknown LineMod object %r" % a.object)
    target = R.LM_OBJ[a.object]
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    dev = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    cache = os.path.join(a.out, "cache")
    os.makedirs(cache, exist_ok=True)
    with open(os.path.join(a.out, "config.json"), "w") as f:
        f.write(C.to_json(cfg))
    needed = min(a.frames, a.steps * a.batch)      # generators fork before CUDA is initialised
    workers = [mp.get_context("fork").Process(
        target=train_data.generate, args=(cfg, a.seed, target, cache, range(w, needed, a.workers)), daemon=True)
        for w in range(a.workers)]
    for w in workers:
        w.start()
    model = M.SwinDePose(cfg).to(dev)
    fast_pointwise_convs(model)
    if a.balance_inputs:
        first = list(range(min(16, needed)))
        for i in first:
            wait_for(train_data.frame_path(cache, i), workers)
        balance_inputs(model, {k: v.to(dev) for k, v in train_data.load_batch(cfg, cache, first, a.object).items()})
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    ckpt = os.path.join(a.out, "%s.pth.tar" % a.object)
    step = 0
    if os.path.exists(ckpt):
        st = torch.load(ckpt, map_location=dev)
        load_effective_state(model, st["model_state"])
        opt.load_state_dict(st["optimizer_state"])
        step = st["it"]
        print("resuming %s at step %d" % (ckpt, step), file=log)
    model.train()
    history, ema, t_last, sec = [], None, time.time(), None
    t_ckpt = time.time()
    stop = min(a.steps, a.stop_at or a.steps)
    while step < stop:
        idx = frame_order(a.seed, step, a.batch, a.frames)
        for i in idx:
            wait_for(train_data.frame_path(cache, i), workers)
        batch = {k: v.to(dev) for k, v in train_data.load_batch(cfg, cache, idx, a.object).items()}
        for g in opt.param_groups:
            g["lr"] = learning_rate(step, a.steps, a.lr)
        loss, terms = losses.total(model(batch), batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        cur = {"all": loss.item(), **{k: v.item() for k, v in terms.items()}}
        if not all(math.isfinite(v) for v in cur.values()):
            raise RuntimeError("step %d: non-finite loss %s" % (step, cur))
        history.append(cur["all"])
        ema = cur if ema is None else {k: 0.98 * ema[k] + 0.02 * cur[k] for k in cur}
        now = time.time()
        sec = now - t_last if sec is None else 0.95 * sec + 0.05 * (now - t_last)
        t_last = now
        if step % a.log_every == 0 or step == stop:
            log.write(progress(step, a.steps, ema, sec) + ("" if log.isatty() else "\n"))
            log.flush()
        if now - t_ckpt > a.ckpt_every or step == stop:
            save(ckpt, model, opt, step, step * a.batch // a.frames, ema["all"])
            t_ckpt = now
    for w in workers:
        w.terminate()
    if log.isatty():
        log.write("\n")
    return history


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="small", help="a reference/config.py name or a config .json")
    ap.add_argument("--object", default="ape", help="LineMod object to train")
    ap.add_argument("--out", required=True, help="output directory (checkpoint, config.json, cache/)")
    ap.add_argument("--steps", type=int, default=7000)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--lr", type=float, default=5e-4, help="peak learning rate (Adam)")
    ap.add_argument("--frames", type=int, default=3500, help="number of distinct cached frames")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="frame generator processes")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    ap.add_argument("--ckpt-every", type=float, default=300, help="seconds between checkpoints")
    ap.add_argument("--log-every", type=int, default=10)
    ap.add_argument("--no-balance-inputs", dest="balance_inputs", action="store_false",
                    help="train the raw input layers unscaled (the first runs' recipe; see NOTES.md)")
    ap.add_argument("--stop-at", type=int, default=0, help="pause after this step (rerun to continue)")
    return ap.parse_args(argv)


def main(argv=None):
    a = parse_args(argv)
    try:
        train(a)
    except (ValueError, KeyError, RuntimeError, OSError) as e:
        print("train.py: error: %s" % e, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
