"""fp16 storage emulated in the reference: every conv/linear weight (rank >= 2) and every leaf
module's float output is rounded to a 16-bit format and widened again, as if the engine stored
it there and computed on in fp32.

verify.py --precision fp16 derives its per-stage tolerances from this emulation (the error an
independent implementation of fp16 storage shows against fp32) and shows with the same
emulation in bfloat16 (8 mantissa bits instead of 11: a conversion that drops bits) that those
tolerances would catch such a conversion. The heads' output layers are left unrounded: the
engine stores the segmentation logits and offsets in fp32 (models/heads.cpp).
"""
import contextlib

import torch

HEAD_OUTPUTS = ("rgbd_seg_layer.3", "ctr_ofst_layer.3", "kp_ofst_layer.3")


def _round(x, dtype):
    if torch.is_tensor(x) and x.is_floating_point():
        return x.to(dtype).to(x.dtype)
    if isinstance(x, tuple):
        return tuple(_round(v, dtype) for v in x)
    if isinstance(x, list):
        return [_round(v, dtype) for v in x]
    return x


@contextlib.contextmanager
def rounded_storage(model, dtype):
    """Within the block, model's leaf modules store their outputs as `dtype` (torch.float16 or
    torch.bfloat16)."""
    saved = {}
    with torch.no_grad():
        for name, p in model.named_parameters():
            if name.endswith(".weight") and p.dim() >= 2:
                saved[name] = p.detach().clone()
                p.copy_(p.to(dtype).to(p.dtype))
    handles = []
    for name, m in model.named_modules():
        if list(m.children()) or any(name == h or name.startswith(h + ".") for h in HEAD_OUTPUTS):
            continue
        handles.append(m.register_forward_hook(lambda _m, _i, out: _round(out, dtype)))
    try:
        yield
    finally:
        for h in handles:
            h.remove()
        with torch.no_grad():
            params = dict(model.named_parameters())
            for name, value in saved.items():
                params[name].copy_(value)
