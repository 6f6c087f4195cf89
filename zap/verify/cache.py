"""On-disk cache of the blocking relation and the grasps, keyed by mesh contents and settings.

A benchmark rerun (or a second process of a pool) loads the relation instead of
sweeping again. Files are written atomically so that parallel workers never read
half a file; a corrupt or foreign file is ignored and rebuilt.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from zap.assembly.repaircache import default_cache_dir  # the one cache folder of every stage

__all__ = ["FORMAT", "cache_path", "default_cache_dir", "load", "save"]

#: Bump when the sweep or search changes, so that what older code computed is not reused
#: (the grasps carry their own :data:`zap.verify.grasp.GRASP_FORMAT`).
FORMAT = 4


def cache_path(folder: Path, digest: str, config_key: str) -> Path:
    return folder / "verify" / f"{digest[:24]}-{config_key}.json"


def load(path: Path, digest: str, config_key: str) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        return None
    if data.get("digest") != digest or data.get("config") != config_key:
        return None
    return data


def save(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` atomically; an unwritable cache folder only costs the cache."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump({"format": FORMAT, **data}, fh)
        os.replace(tmp, path)
    except OSError:
        return
