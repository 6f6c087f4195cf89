"""Part ids are mesh file stems; this orders them the way people number parts.

It sits at the bottom layer (beside ``errors``) because every stage lists
parts, including the mesh-free parser and planner, which may not import
``zap.assembly``.
"""

from __future__ import annotations

import re


def natural_key(text: str) -> tuple:
    """Order "2" before "10" (and numbers before names), so tables and ties read naturally."""
    return tuple((0, int(t)) if t.isdigit() else (1, t) for t in re.split(r"(\d+)", text) if t)
