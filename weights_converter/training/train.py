#!/usr/bin/python3
"""Train SwinDePose (reference/model.py) from scratch on rendered depth of a LineMod object.

    train.py --config small --object ape --out DIR [--steps 7000] [--batch 4] [--lr 5e-4]
             [--frames 3500] [--seed 0] [--workers 2] [--threads 1] [--ckpt-every 300] [--stop-at S]
             [--device auto|cpu|cuda] [--render-workers N] [--amp] [--minutes M]
             [--val-frames 64] [--val-every 500]

Frames come from synth.py (random scenes of the LM-O meshes with sensor effects) through the
project's preprocessing (reference/preprocess.py), rendered by a pool of forked processes
(train_data.py: each frame's noiseless render is cached in DIR/cache; every reuse of a frame
redraws its sensor noise, drop-outs and sampled points). Two ways to feed the network:

- streamed (the default, `--workers` processes): the samples of each step are rendered just
  ahead of it, epoch 0 in frame order, later epochs in a seeded shuffle. The same seed gives
  the same samples, batches and initial weights, and a paused run resumes to the same weights.
- resident (`--render-workers N`): N processes render frames 0, 1, ... (and, past --frames,
  their next epochs) into a store on the training device; each step draws its batch from the
  frames stored so far, so a GPU never waits for the CPUs. Which frames a step sees depends on
  the rendering speed: not reproducible step for step.

Losses are the official ones (losses.py). DIR/<object>.pth.tar is an official-format checkpoint
(model_state, epoch, it, best_prec, optimizer_state, amp), rewritten every --ckpt-every seconds
and at the end (or at --stop-at, or when --minutes have passed); the same command again resumes
from it. Every --val-every steps and at the end the network is scored on --val-frames frames of
the validation stream (validation.py: ADD(S) of a keypoint-vote + Kabsch pose in torch; never the
test stream): DIR/val.json maps step -> score, DIR/last.pth.tar holds the weights last scored,
DIR/best.pth.tar the best scored, and at the end DIR/<object>.vkpw is best.pth.tar converted
(convert.py). DIR/config.json is the configuration for `convert.py --config`. `--amp` trains in
mixed precision on CUDA (float16 autocast with a gradient scaler; layer norms, softmaxes, the
losses and the validation pose fit in float32). `--minutes M` stops after M minutes (from the start, rendering
included) and then runs the learning-rate schedule against that time: the rate follows whichever
of the steps and the time is further along. The last line is a one-line summary.

On a GPU machine (one H100, 16 cores, ~10 minutes):

    /usr/bin/python3 weights_converter/training/train.py --config small --object ape --out runs/ape_gpu \\
        --device cuda --render-workers 14 --amp --batch 64 --lr 2e-3 --steps 1000000 \\
        --frames 60000 --minutes 9 --val-frames 64 --val-every 500

(--steps only bounds the schedule: the 9 minutes end the run.)
"""
import argparse
import collections
import contextlib
import itertools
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

if __package__ in (None, ""):  # run as a file: import the package from the repository root
    sys.path[0] = os.path.abspath(os.path.join(__file__, "..", "..", ".."))

from weights_converter import checkpoint  # noqa: E402
from weights_converter.conversion import convert  # noqa: E402
from weights_converter.training import losses  # noqa: E402
from weights_converter.training import train_data  # noqa: E402
from weights_converter.training import validation  # noqa: E402
from weights_converter.reference import config as C  # noqa: E402
from weights_converter.reference import model as M  # noqa: E402
from weights_converter.reference import render as R  # noqa: E402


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
    """(frame index, epoch) of each sample of the batch of `step`: epoch 0 in order, later epochs
    a seeded shuffle."""
    out = []
    for j in range(step * batch, (step + 1) * batch):
        e, p = divmod(j, n_frames)
        out.append((p if e == 0 else int(np.random.RandomState([seed, e]).permutation(n_frames)[p]), e))
    return out


def learning_rate(done, peak):
    """Linear warm-up over the first 2 % of the run, then cosine decay to 1 % of the peak;
    `done` is the fraction of the run completed once this step is taken (0-1]."""
    warm = 0.02
    if done < warm:
        return peak * done / warm
    return peak * (0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * min(1.0, (done - warm) / (1 - warm)))))


def pick_device(name):
    """torch.device for --device (auto: CUDA when available)."""
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: CUDA is not available here (torch %s%s); use --device cpu"
                         % (torch.__version__, "" if torch.version.cuda else ", built without CUDA"))
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    return torch.device(name)


def single_threaded():
    """Pool initializer: a renderer uses one core (the pool's size is the parallelism)."""
    import cv2
    cv2.setNumThreads(1)
    torch.set_num_threads(1)


class RunAhead:
    """Jobs of a process pool started ahead of their use: at most `ahead` pending, results
    returned in job order."""

    def __init__(self, pool, fn, jobs, ahead):
        self.pool, self.fn, self.jobs, self.ahead = pool, fn, iter(jobs), ahead
        self.pending = collections.deque()
        self._submit()

    def _submit(self):
        while len(self.pending) < self.ahead:
            job = next(self.jobs, None)
            if job is None:
                return
            self.pending.append(self.pool.apply_async(self.fn, (job,)))

    def __iter__(self):
        while self.pending:
            yield self.next()

    def next(self):
        """The next result, waiting for it."""
        r = self.pending.popleft().get()
        self._submit()
        return r

    def finished(self):
        """The results ready now at the head of the queue, without waiting."""
        out = []
        while self.pending and self.pending[0].ready():
            out.append(self.pending.popleft().get())
        self._submit()
        return out


def sample_job(job):
    """(index, the training sample (index, epoch)) for a pool worker."""
    cfg, seed, index, epoch, target, cache = job
    return index, train_data.training_sample(cfg, seed, index, epoch, target, cache)


class StreamedBatches:
    """Each step's samples (frame_order), rendered just ahead of the step: deterministic."""

    def __init__(self, pool, n_workers, a, cfg, target, cache, first_step, device):
        jobs = ((cfg, a.seed, i, e, target, cache)
                for step in itertools.count(first_step) for i, e in frame_order(a.seed, step, a.batch, a.frames))
        self.samples = RunAhead(pool, sample_job, jobs, 2 * a.batch + n_workers)
        self.batch, self.device = a.batch, device
        self.rendered = 0

    def next(self, step):
        frames = [self.samples.next()[1] for _ in range(self.batch)]
        self.rendered += len(frames)
        return {k: v.to(self.device) for k, v in train_data.stack(frames).items()}


class ResidentBatches:
    """Samples kept on the device, slot i holding frame i's latest epoch, filled as the pool
    renders frames 0, 1, ... and then their next epochs; a step's batch is a seeded uniform draw
    from the frames stored by then."""

    def __init__(self, pool, n_workers, a, cfg, target, cache, device):
        jobs = ((cfg, a.seed, j % a.frames, j // a.frames, target, cache) for j in itertools.count())
        self.samples = RunAhead(pool, sample_job, jobs, 4 * n_workers)
        self.capacity, self.batch, self.device = a.frames, a.batch, device
        self.store, self.filled, self.rendered = None, 0, 0
        self.draws = torch.Generator().manual_seed(a.seed)

    def _put(self, index, frame):
        if self.store is None:
            self.store = {k: torch.empty((self.capacity,) + v.shape, dtype=torch.from_numpy(v).dtype,
                                         device=self.device) for k, v in frame.items()}
        for k, v in frame.items():
            self.store[k][index].copy_(torch.from_numpy(v))
        self.filled = max(self.filled, index + 1)
        self.rendered += 1

    def next(self, step):
        for index, frame in self.samples.finished():
            self._put(index, frame)
        while self.filled < min(self.batch, self.capacity):
            self._put(*self.samples.next())
        idx = torch.randint(self.filled, (self.batch,), generator=self.draws).to(self.device)
        return {k: v[idx] for k, v in self.store.items()}


def save(path, model, opt, step, epoch, loss):
    checkpoint.save(path, effective_state(model), opt.state_dict(), epoch, step, loss)


def progress(step, steps, ema, sec):
    n = 24 * step // steps
    eta = sec * (steps - step)
    return "\rstep %d/%d [%s%s] loss %.4f (seg %.4f kp %.4f ctr %.4f) %.2f s/step eta %d:%02d " % (
        step, steps, "#" * n, "." * (24 - n), ema["all"], ema["seg"], ema["kp"], ema["ctr"], sec,
        eta // 3600, eta % 3600 // 60)


class Validator:
    """Scores the network on the validation frames and keeps val.json, last.pth.tar, best.pth.tar."""

    def __init__(self, out_dir, frames, cfg, object_name, device, batch, autocast):
        self.frames = [train_data.stack(frames[i:i + batch]) for i in range(0, len(frames), batch)]
        self.kps = train_data.object_keypoints(object_name, device)
        self.cfg, self.device, self.autocast = cfg, device, autocast
        self.scorer = validation.Scorer(object_name, cfg, device)
        self.out_dir = out_dir
        self.scores = self._read_scores()

    def _read_scores(self):
        path = os.path.join(self.out_dir, "val.json")
        if not os.path.exists(path):
            return {}
        with open(path) as f:
            return json.load(f)

    def best(self):
        """(step, score) of the best score so far; (None, None) before the first."""
        best = (None, None)
        for step, sc in self.scores.items():
            best = (step, sc) if validation.better(sc, best[1]) else best
        return best

    def score(self, model):
        """The validation score of `model` (left in the mode it was in)."""
        was_training = model.training
        model.eval()
        add, kp = [], []
        with torch.no_grad():
            for raw in self.frames:
                b = train_data.network_batch(self.cfg, {k: v.to(self.device) for k, v in raw.items()}, *self.kps)
                with self.autocast():
                    out = model(b)
                a_, k_ = self.scorer.frame_errors(out, b)
                add.append(a_.cpu().numpy())
                kp.append(k_.cpu().numpy())
        model.train(was_training)
        return validation.Scorer.summary(np.concatenate(add), np.concatenate(kp))

    def record(self, step, model, opt, epoch, loss):
        """Score the weights of `step`, save them as last.pth.tar (and best.pth.tar when best)."""
        sc = self.score(model)
        is_best = validation.better(sc, self.best()[1])
        self.scores[str(step)] = sc
        save(os.path.join(self.out_dir, "last.pth.tar"), model, opt, step, epoch, loss)
        if is_best:
            save(os.path.join(self.out_dir, "best.pth.tar"), model, opt, step, epoch, loss)
        with open(os.path.join(self.out_dir, "val.json.partial"), "w") as f:
            json.dump(self.scores, f, indent=1, sort_keys=True)
        os.replace(os.path.join(self.out_dir, "val.json.partial"), os.path.join(self.out_dir, "val.json"))
        return sc


def autocast_for(device, enabled):
    """A context-manager factory: float16 mixed precision on `device` when enabled."""
    if not enabled:
        return contextlib.nullcontext
    return lambda: torch.autocast(device_type=device.type, dtype=torch.float16)


def heads_in_float32(out):
    """The three outputs the losses read, in float32."""
    return {k: out[k].float() for k in ("head.pred_rgbd_segs", "head.pred_kp_ofs", "head.pred_ctr_ofs")}


def train(a, log=sys.stderr):
    """Run (or resume) the training of argparse namespace `a`; returns this run's step losses."""
    t_start = time.time()
    cfg = checkpoint.resolve_config(a.config)
    if a.object not in R.LM_OBJ:
        raise ValueError("unknown LineMod object %r" % a.object)
    if a.val_frames < 1:
        raise ValueError("--val-frames must be at least 1 (the validation score picks the weights)")
    target = R.LM_OBJ[a.object]
    dev = pick_device(a.device)
    if a.amp and dev.type != "cuda":
        raise ValueError("--amp needs CUDA (float16 autocast); on the CPU training runs in float32")
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    cache = os.path.join(a.out, "cache")
    os.makedirs(cache, exist_ok=True)
    with open(os.path.join(a.out, "config.json"), "w") as f:
        f.write(C.to_json(cfg))
    n_workers = a.render_workers or a.workers
    pool = mp.get_context("fork").Pool(n_workers, initializer=single_threaded)   # before CUDA starts
    try:
        return run(a, cfg, target, dev, cache, pool, n_workers, t_start, log)
    finally:
        pool.terminate()
        pool.join()


def run(a, cfg, target, dev, cache, pool, n_workers, t_start, log):
    """train()'s body once the pool of renderers is up."""
    def run_ahead(fn, jobs):
        return RunAhead(pool, fn, jobs, 2 * n_workers)
    autocast = autocast_for(dev, a.amp)
    validator = Validator(a.out, validation.validation_frames(run_ahead, cfg, a.seed, target, a.val_frames),
                          cfg, a.object, dev, a.batch, autocast)
    kps = train_data.object_keypoints(a.object, dev)
    model = M.SwinDePose(cfg).to(dev)
    fast_pointwise_convs(model)
    if a.balance_inputs:
        first = [(cfg, a.seed, i, 0, target, cache) for i in range(min(16, a.frames, a.steps * a.batch))]
        raw = train_data.stack([s for _, s in run_ahead(sample_job, first)])
        balance_inputs(model, train_data.network_batch(cfg, {k: v.to(dev) for k, v in raw.items()}, *kps))
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    scaler = torch.cuda.amp.GradScaler(enabled=a.amp)
    ckpt = os.path.join(a.out, "%s.pth.tar" % a.object)
    step = 0
    if os.path.exists(ckpt):
        st = torch.load(ckpt, map_location=dev)
        load_effective_state(model, st["model_state"])
        opt.load_state_dict(st["optimizer_state"])
        step = st["it"]
        print("resuming %s at step %d" % (ckpt, step), file=log)
    batches = ResidentBatches(pool, n_workers, a, cfg, target, cache, dev) if a.render_workers else \
        StreamedBatches(pool, n_workers, a, cfg, target, cache, step, dev)
    model.train()
    history, ema, t_last, sec = [], None, time.time(), None
    t_ckpt = t_loop = time.time()
    limit_s = a.minutes * 60 - (t_loop - t_start) if a.minutes else 0
    stop = min(a.steps, a.stop_at or a.steps)
    while step < stop and not (limit_s and time.time() - t_loop >= limit_s):
        b = train_data.network_batch(cfg, batches.next(step), *kps)
        done = (step + 1) / a.steps
        if limit_s:
            done = max(done, (time.time() - t_loop) / limit_s)
        for g in opt.param_groups:
            g["lr"] = learning_rate(done, a.lr)
        cur = train_step(model, opt, scaler, autocast, b)
        step += 1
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
        if now - t_ckpt > a.ckpt_every:
            save(ckpt, model, opt, step, step * a.batch // a.frames, ema["all"])
            t_ckpt = now
        if step % a.val_every == 0 and step < stop:
            validator.record(step, model, opt, step * a.batch // a.frames, ema["all"])
    if log.isatty():
        log.write("\n")
    loss_now = ema["all"] if ema else float("nan")
    save(ckpt, model, opt, step, step * a.batch // a.frames, loss_now)
    if str(step) not in validator.scores:
        validator.record(step, model, opt, step * a.batch // a.frames, loss_now)
    vkpw_path = os.path.join(a.out, "%s.vkpw" % a.object)
    convert.convert(os.path.join(a.out, "best.pth.tar"), vkpw_path, os.path.join(a.out, "config.json"), a.object)
    log.write(summary(a, cfg, dev, step, len(history), batches.rendered, time.time() - t_start, loss_now,
                      validator, vkpw_path) + "\n")
    log.flush()
    return history


def train_step(model, opt, scaler, autocast, batch):
    """One optimiser step on `batch`; returns the loss and its terms as floats."""
    with autocast():
        out = model(batch)
    loss, terms = losses.total(heads_in_float32(out), batch)
    opt.zero_grad()
    scaler.scale(loss).backward()
    scaler.step(opt)
    scaler.update()
    return {"all": loss.item(), **{k: v.item() for k, v in terms.items()}}


def summary(a, cfg, dev, step, run_steps, rendered, seconds, loss, validator, vkpw_path):
    """The run's one-line summary."""
    score = validator.scores[str(step)]
    best_step, best = validator.best()
    return ("train.py: %s %s on %s%s: step %d (%d this run, %d samples rendered) in %.1f min, loss %.4f; "
            "validation (%d frames) at step %d: ADD(S)<0.1d %.3f, mean ADD/d %.3f; best step %s (%.3f) -> %s"
            % (a.object, cfg["name"], dev.type, " amp" if a.amp else "", step, run_steps, rendered, seconds / 60,
               loss, a.val_frames, step, score["acc"], score["mean_add_d"], best_step, best["acc"], vkpw_path))


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="small", help="a reference/config.py name or a config .json")
    ap.add_argument("--object", default="ape", help="LineMod object to train")
    ap.add_argument("--out", required=True, help="output directory (checkpoints, val.json, config.json, cache/)")
    ap.add_argument("--steps", type=int, default=7000)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--lr", type=float, default=5e-4, help="peak learning rate (Adam)")
    ap.add_argument("--frames", type=int, default=3500, help="number of distinct frames")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="renderer processes (streamed batches)")
    ap.add_argument("--render-workers", type=int, default=0,
                    help="renderer processes filling a store of frames on the device (resident batches)")
    ap.add_argument("--device", choices=("auto", "cpu", "cuda"), default="auto", help="auto: CUDA when available")
    ap.add_argument("--amp", action="store_true", help="float16 mixed precision with gradient scaling (CUDA only)")
    ap.add_argument("--minutes", type=float, default=0, help="stop after this many minutes (0: no limit)")
    ap.add_argument("--val-frames", type=int, default=64, help="validation-stream frames scored")
    ap.add_argument("--val-every", type=int, default=500, help="steps between validations")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    ap.add_argument("--ckpt-every", type=float, default=300, help="seconds between checkpoints")
    ap.add_argument("--log-every", type=int, default=10)
    ap.add_argument("--no-balance-inputs", dest="balance_inputs", action="store_false",
                    help="train the raw input layers unscaled (no balance_inputs scaling)")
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
