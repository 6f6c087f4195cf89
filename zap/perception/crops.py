"""Cut each segmented instance out of every view and collect its fused point cloud."""

from __future__ import annotations

import numpy as np

from zap.perception.capture import Capture
from zap.perception.observations import PartObservation, ViewCrop
from zap.perception.segment import Segmentation


def crop_window(mask: np.ndarray, pad: int) -> tuple[int, int, int, int]:
    """Mask bounding box grown by ``pad`` px plus 10 % of its size, clipped to the image."""
    ys, xs = np.nonzero(mask)
    x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
    px, py = pad + (x1 - x0) // 10, pad + (y1 - y0) // 10
    h, w = mask.shape
    return int(max(0, x0 - px)), int(max(0, y0 - py)), int(min(w, x1 + px)), int(min(h, y1 + py))


def thin_points(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per ``voxel`` cell: the three views see the same surface several times over."""
    if voxel <= 0 or len(points) == 0:
        return points.astype(np.float32)
    _, first = np.unique(np.floor(points / voxel).astype(np.int64), axis=0, return_index=True)
    return points[np.sort(first)].astype(np.float32)


def part_observations(capture: Capture, seg: Segmentation, ids: list[str], pad: int = 8,
                      points_voxel: float = 0.001) -> dict[str, PartObservation]:
    """One :class:`PartObservation` per instance, keyed by ``ids[label - 1]``.

    A view in which the instance has no pixel is left out of its ``views``.
    """
    parts = {}
    for label, pid in enumerate(ids, start=1):
        views = {}
        for view in capture.rig.views:
            mask = seg.labels[view] == label
            if not mask.any():
                continue
            x0, y0, x1, y1 = crop_window(mask, pad)
            views[view] = ViewCrop(capture.rgb[view][y0:y1, x0:x1].copy(),
                                   capture.depth[view][y0:y1, x0:x1].copy(),
                                   mask[y0:y1, x0:x1].copy(), (x0, y0, x1, y1))
        parts[pid] = PartObservation(pid, thin_points(seg.clusters[label - 1], points_voxel), views)
    return parts
