"""Shared fixtures: where the real assets are, and small generated assemblies."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest


def find_real_dir() -> Path:
    """The real assets: $ZAP_REAL_DATA, else ``shared/`` beside this checkout (as in CI), else
    ``shared/`` beside the repository this one was cloned from (a clone in /tmp)."""
    repo = Path(__file__).resolve().parents[1]
    candidates = [Path(os.environ["ZAP_REAL_DATA"])] if os.environ.get("ZAP_REAL_DATA") else []
    candidates.append(repo.parent / "shared" / "data" / "real")
    origin = subprocess.run(["git", "-C", str(repo), "config", "remote.origin.url"],
                            capture_output=True, text=True).stdout.strip()
    if origin and "://" not in origin:
        candidates.append(Path(origin).resolve().parent / "shared" / "data" / "real")
    return next((c for c in candidates if c.is_dir()), candidates[0])


REAL_DIR = find_real_dir()
REAL_ASSEMBLIES = sorted(p.name for p in REAL_DIR.iterdir() if (p / "assembly.json").exists()) \
    if REAL_DIR.exists() else []


def real_path(name: str) -> Path:
    path = REAL_DIR / name
    if not path.exists():
        pytest.skip(f"real asset {path} not available")
    return path


@pytest.fixture
def real_dir() -> Path:
    if not REAL_DIR.exists():
        pytest.skip(f"{REAL_DIR} not available")
    return REAL_DIR
