"""Any camera to the model's input, in numpy: the mapping src/preprocess/camera_mapping.h states
(nearest-neighbour resize that covers the model's W x H with the aspect ratio kept, centre crop,
intrinsics adjusted). Integer index arithmetic, so that vkpose's mapped depth equals this one bit
for bit; the intrinsics in float64 in the same order of operations."""
import numpy as np

MAX_UPSCALE = 2.0


def plan(w, h, W, H, fit="resize", crop=None, max_upscale=MAX_UPSCALE):
    """(rw, rh, x0, y0, src_col, src_row) for a w x h image and a W x H model input; fit "resize"
    (cover, centre crop) or "crop" (no resize; crop = (x0, y0) or None for centred)."""
    sizes = f"the depth image is {w}x{h}, the model takes {W}x{H}: "
    if fit == "crop":
        rw, rh = w, h
        x0, y0 = crop if crop is not None else ((w - W) // 2, (h - H) // 2)
        if w < W or h < H or x0 < 0 or y0 < 0 or x0 + W > w or y0 + H > h:
            raise ValueError(sizes + f"the {W}x{H} crop window at ({x0}, {y0}) does not fit in the image")
    else:
        if W * h >= H * w:
            rw, rh = W, max(H, (2 * h * W + w) // (2 * w))
        else:
            rw, rh = max(W, (2 * w * H + h) // (2 * h)), H
        if rw > max_upscale * w or rh > max_upscale * h:
            raise ValueError(sizes + f"covering it needs an upscale by {rw / w:g}, at most {max_upscale:g} is allowed")
        x0, y0 = (rw - W) // 2, (rh - H) // 2
    src_col = (2 * (np.arange(W, dtype=np.int64) + x0) + 1) * w // (2 * rw)
    src_row = (2 * (np.arange(H, dtype=np.int64) + y0) + 1) * h // (2 * rh)
    return rw, rh, x0, y0, src_col, src_row


def map_frame(depth, K, W, H, fit="resize", crop=None):
    """depth [h, w] (any dtype; or a colour image [h, w, 3], mapped the same way), K = (fx, fy, cx,
    cy) -> (depth [H, W] (or [H, W, 3]), (fx', fy', cx', cy'))."""
    h, w = depth.shape[:2]
    rw, rh, x0, y0, src_col, src_row = plan(w, h, W, H, fit, crop)
    if (w, h) == (W, H):
        return depth.copy(), tuple(float(k) for k in K)
    fx, fy, cx, cy = (float(k) for k in K)
    sx, sy = rw / w, rh / h
    mapped = depth[src_row[:, None], src_col[None, :]]
    return mapped, (fx * sx, fy * sy, (cx + 0.5) * sx - 0.5 - x0, (cy + 0.5) * sy - 0.5 - y0)
