"""The official training losses (SwinDePose apps/train_lm.py, models/loss.py), written anew.

loss = 2 * focal(seg) + 1 * L1(keypoint offsets) + 1 * L1(centre offsets)
"""
import torch.nn.functional as F

WEIGHTS = {"seg": 2.0, "kp": 1.0, "ctr": 1.0}


def focal_loss(logits, labels, gamma=2.0):
    """Mean over points of -(1 - p_t)^gamma log p_t; p_t is not differentiated (as officially).
    logits [B, C, N], labels [B, N]."""
    logp = F.log_softmax(logits, dim=1).gather(1, labels[:, None]).view(-1)
    return (-(1 - logp.detach().exp()) ** gamma * logp).mean()


def offset_l1(pred, target, labels):
    """Official of_l1_loss, summed: per batch item and keypoint, the absolute error summed over
    object points and xyz / (number of object points + 1e-3). pred [B, K, N, 3], target [B, N, K, 3] or [B, N, 3]."""
    w = (labels > 0).float()[:, None, :, None]                        # [B, 1, N, 1]
    b, k, n, _ = pred.shape
    err = (pred - target.reshape(b, n, k, 3).permute(0, 2, 1, 3)).abs() * w
    return (err.sum(dim=(2, 3)) / (w.sum(dim=(2, 3)) + 1e-3)).sum()


def total(out, batch):
    """(weighted sum, dict of the three terms) from a model output and a train_data batch."""
    t = {"seg": focal_loss(out["head.pred_rgbd_segs"], batch["labels"]),
         "kp": offset_l1(out["head.pred_kp_ofs"], batch["kp_targ_ofst"], batch["labels"]),
         "ctr": offset_l1(out["head.pred_ctr_ofs"], batch["ctr_targ_ofst"], batch["labels"])}
    return sum(WEIGHTS[k] * v for k, v in t.items()), t
