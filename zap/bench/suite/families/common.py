"""Helpers shared by the family modules: picking a layout that has exactly ``n`` parts."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np


def pick(rng: np.random.Generator, options: Iterable[tuple], family: str, n: int) -> tuple:
    """One of the layouts whose part count is ``n``; ValueError when the family has none."""
    found: Sequence[tuple] = list(options)
    if not found:
        raise ValueError(f"family '{family}' cannot make an assembly of {n} parts")
    return found[int(rng.integers(len(found)))]


def split(total: int, bins: int, rng: np.random.Generator) -> list[int]:
    """Split ``total`` into ``bins`` near-equal integers, the remainder placed at random."""
    base = [total // bins] * bins
    for i in rng.permutation(bins)[: total % bins]:
        base[int(i)] += 1
    return base


def key(*values: float | str) -> str:
    """Duplicate-group key: parts with equal keys are the same shape up to a rigid motion."""
    return "|".join(f"{v:.3f}" if isinstance(v, float) else str(v) for v in values)
