"""Name the segmented instances with the digital twin's part ids, from where they lie.

The twin knows where it staged each part (the staging transforms), so an
instance is the part whose staged bounding box holds most of its points.
Assignment is one-to-one (Hungarian); an instance that no box claims by at least
half of its points is reported and named ``unmatched-<k>``. This is the only
place where twin knowledge meets the observations, and it uses positions only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

MIN_INSIDE = 0.5
AMBIGUOUS_INSIDE = 0.2


@dataclass
class Association:
    ids: list[str]  # one per instance, in label order
    inside: np.ndarray  # (instances, parts) fraction of each instance's points in each box
    unmatched: list[str] = field(default_factory=list)  # instance ids without a part
    unseen: list[str] = field(default_factory=list)  # part ids without an instance
    ambiguous: list[str] = field(default_factory=list)  # instances in two parts' boxes

    def report(self) -> dict:
        return {"matched": len(self.ids) - len(self.unmatched), "unmatched": self.unmatched,
                "unseen_parts": self.unseen, "ambiguous": self.ambiguous,
                "errors": len(self.unmatched) + len(self.unseen) + len(self.ambiguous)}


def associate(clusters: list[np.ndarray], part_ids: list[str], boxes: np.ndarray,
              margin: float) -> Association:
    """Match instance point sets to parts by their staged boxes (P, 2, 3), grown by ``margin``."""
    lo, hi = boxes[:, 0] - margin, boxes[:, 1] + margin
    inside = np.zeros((len(clusters), len(part_ids)))
    sizes = np.array([len(pts) for pts in clusters], dtype=float)
    for i, pts in enumerate(clusters):
        pts = pts[:: max(1, len(pts) // 5000)]  # a few thousand points decide as well as all
        within = np.all((pts[:, None, :] >= lo[None]) & (pts[:, None, :] <= hi[None]), axis=2)
        inside[i] = within.mean(axis=0)
    ids = [f"unmatched-{i}" for i in range(len(clusters))]
    taken: set[int] = set()
    if inside.size:
        # maximise the number of points explained, so a stray fragment inside a part's box
        # cannot take that part's id from the instance that is the part
        for r, c in zip(*linear_sum_assignment(-inside * sizes[:, None]), strict=True):
            if inside[r, c] >= MIN_INSIDE:
                ids[r] = part_ids[c]
                taken.add(int(c))
    result = Association(ids, inside)
    result.unmatched = [i for i in ids if i.startswith("unmatched-")]
    result.unseen = [pid for j, pid in enumerate(part_ids) if j not in taken]
    result.ambiguous = [ids[i] for i in range(len(clusters))
                        if (inside[i] >= AMBIGUOUS_INSIDE).sum() >= 2]
    return result
