"""Segmentation quality against the renderer's ground truth (evaluation only).

Per view: each ground-truth part with at least ``MIN_VISIBLE_PX`` pixels is
matched one-to-one to a predicted instance by maximum IoU (Hungarian); the
view's mIoU is the mean over those parts, 0 for a part left unmatched.
Across the three views, pixel overlaps are summed per (part, instance) and a
part's *share* in an instance is the fraction of all its pixels that fell in it:

- merged: the part holds >= 20 % of its pixels in an instance that also holds
  >= 20 % of another part's pixels (a two-part merge counts 2);
- split: the part has >= 10 % of its pixels in each of two or more instances;
- missed: no instance holds half of the part's pixels;
- spurious: an instance whose pixels are mostly table/background.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from zap.perception.camera import VIEWS, base_view

MIN_VISIBLE_PX = 20
MERGE_SHARE, SPLIT_SHARE, FOUND_SHARE = 0.2, 0.1, 0.5


def overlap(pred: np.ndarray, gt: np.ndarray, n_pred: int, n_gt: int) -> np.ndarray:
    """Pixel counts (n_gt + 1, n_pred + 1) of every (ground truth, prediction) label pair."""
    flat = gt.astype(np.int64).reshape(-1) * (n_pred + 1) + pred.astype(np.int64).reshape(-1)
    return np.bincount(flat, minlength=(n_gt + 1) * (n_pred + 1)).reshape(n_gt + 1, n_pred + 1)


def view_iou(counts: np.ndarray) -> dict[int, float]:
    """IoU per visible ground-truth part (1-based ids) under the best one-to-one matching."""
    inter = counts[1:, 1:].astype(float)
    gt_px = counts[1:, :].sum(axis=1)
    pred_px = counts[:, 1:].sum(axis=0)
    union = gt_px[:, None] + pred_px[None, :] - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    visible = np.flatnonzero(gt_px >= MIN_VISIBLE_PX)
    result = {int(g) + 1: 0.0 for g in visible}
    if iou.size:
        rows, cols = linear_sum_assignment(-iou)
        for r, c in zip(rows, cols, strict=True):
            if r in visible:
                result[int(r) + 1] = float(iou[r, c])
    return result


def segmentation_metrics(labels: dict[str, np.ndarray], gt: dict[str, np.ndarray],
                         n_parts: int, n_clusters: int) -> dict:
    """mIoU per view and merged/split/missed/spurious counts; see the module docstring."""
    per_view = {v: overlap(labels[v], gt[v], n_clusters, n_parts) for v in labels}
    total = sum(per_view.values())
    part_px = total[1:, :].sum(axis=1).astype(float)
    share = np.divide(total[1:, 1:], part_px[:, None], out=np.zeros((n_parts, n_clusters)),
                      where=part_px[:, None] > 0)
    big = share >= MERGE_SHARE
    merged = big & (big.sum(axis=0, keepdims=True) >= 2)
    split = (share >= SPLIT_SHARE).sum(axis=1) >= 2
    missed = share.max(axis=1, initial=0.0) < FOUND_SHARE
    cluster_px = total[:, 1:].sum(axis=0)
    spurious = total[0, 1:] > 0.5 * cluster_px
    ious = {v: view_iou(c) for v, c in per_view.items()}
    miou = {v: float(np.mean(list(d.values()))) if d else 0.0 for v, d in ious.items()}
    return {
        "miou": miou,
        "miou_mean": float(np.mean(list(miou.values()))),
        "parts": n_parts,
        "clusters": n_clusters,
        "merged": int(merged.any(axis=1).sum()),
        "split": int(split.sum()),
        "missed": int(missed.sum()),
        "spurious": int(spurious.sum()),
    }


def cluster_majority(labels: dict[str, np.ndarray], gt: dict[str, np.ndarray], n_parts: int,
                     n_clusters: int) -> np.ndarray:
    """Ground-truth part index (0-based, -1 = background) holding most of each instance's pixels."""
    total = sum(overlap(labels[v], gt[v], n_clusters, n_parts) for v in labels)
    return total[:, 1:].argmax(axis=0) - 1


def miou_by_view(miou: dict[str, float]) -> dict[str, float]:
    """Per-camera mIoU as front, side, top: a tiled view's is the mean over its tiles."""
    return {view: float(np.mean([m for cam, m in miou.items() if base_view(cam) == view]))
            for view in VIEWS if any(base_view(cam) == view for cam in miou)}
