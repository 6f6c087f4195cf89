"""Write an assembly folder (``<id>.obj`` per part + ``assembly.json``) and recognise one.

``assembly.json`` is written last and via a rename, so a folder that has one
is complete; the stored mesh digest of the *written* meshes lets a resumed
build tell an intact folder from a damaged one without re-checking geometry.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import trimesh

from zap.assembly import Assembly, load_assembly
from zap.errors import ZapError


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_assembly(assembly: Assembly, folder: str | Path,
                   statistics: dict[str, Any] | None = None) -> Path:
    """Write meshes and metadata; returns the folder. Stale part meshes there are removed.

    With ``statistics`` the metadata also records them plus the digest of the
    meshes as read back from disk (what planners and the verifier will see).
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    meta_path = out / "assembly.json"
    if meta_path.exists():
        meta_path.unlink()  # the folder is incomplete until the metadata is back
    for stale in out.glob("*.obj"):
        if stale.stem not in assembly.parts:
            stale.unlink()
    for pid, part in assembly.parts.items():
        text = trimesh.exchange.obj.export_obj(part.mesh, include_normals=False,
                                               include_color=False, include_texture=False,
                                               digits=9)
        _atomic_write(out / f"{pid}.obj", text)
    meta = dict(assembly.metadata)
    meta.setdefault("name", assembly.name)
    _atomic_write(meta_path, json.dumps(meta, indent=1))
    if statistics is not None:
        meta["statistics"] = {**statistics, "mesh_digest": load_assembly(out).mesh_digest()}
        _atomic_write(meta_path, json.dumps(meta, indent=1))
    return out


def intact(folder: Path, expect: dict[str, Any]) -> dict[str, Any] | None:
    """The stored metadata if ``folder`` holds a complete assembly matching ``expect``."""
    meta_path = folder / "assembly.json"
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        if any(meta.get(k) != v for k, v in expect.items()) or "statistics" not in meta:
            return None
        loaded = load_assembly(folder)
    except (ZapError, json.JSONDecodeError, OSError, ValueError):
        return None
    if len(loaded) != meta["statistics"].get("n_parts") or \
            loaded.mesh_digest() != meta["statistics"].get("mesh_digest"):
        return None
    return meta
