"""Shared fixtures: where the real assets are, and small generated assemblies."""

from __future__ import annotations

from pathlib import Path

import pytest

REAL_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"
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
