"""Copies of assemblies with shuffled part ids, so no benchmark number rests on file names.

Real assets and datasets number their parts by hand, and the base is usually
"0": a planner that broke ties by id order would look clever there for free.
The benchmark therefore plans on copies whose mesh files are renamed by a seeded
permutation; every id reference in ``assembly.json`` and ``config.json`` follows
the permutation, and ``assembly.json`` records it under ``relabel`` (evaluation
only) so a result can be mapped back to the original parts.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from zap.assembly.load import discover_meshes, inside_folder, read_json
from zap.errors import ZapError
from zap.ids import natural_key

#: assembly.json fields whose keys are part ids
_KEYED_FIELDS = ("parts", "ground_truth")


def shuffled_ids(ids: list[str], seed: int) -> dict[str, str]:
    """Old id -> new id: the numbers 0..n-1 dealt out by a seeded permutation."""
    ordered = sorted(ids, key=natural_key)
    perm = np.random.default_rng(seed).permutation(len(ordered))
    return {old: str(int(k)) for old, k in zip(ordered, perm, strict=True)}


def _mesh_files(folder: Path, meta: dict[str, Any]) -> dict[str, Path]:
    files = discover_meshes(folder, [])
    for pid, info in (meta.get("parts") or {}).items():
        if isinstance(info, dict) and "file" in info:
            files[str(pid)] = inside_folder(folder, str(info["file"]), folder / "assembly.json")
    return files


def _remap_meta(meta: dict[str, Any], ids: dict[str, str]) -> dict[str, Any]:
    """Every id reference of assembly.json under the new ids (``file`` entries are dropped:
    the copies are named by their ids)."""
    out = dict(meta)
    for key in _KEYED_FIELDS:
        if isinstance(meta.get(key), dict):
            out[key] = {ids.get(str(k), str(k)): v for k, v in meta[key].items()}
    if isinstance(out.get("parts"), dict):
        out["parts"] = {k: {f: x for f, x in v.items() if f != "file"} if isinstance(v, dict) else v
                        for k, v in out["parts"].items()}
    if meta.get("base_part") is not None:
        out["base_part"] = ids[str(meta["base_part"])]
    if isinstance(meta.get("mates"), list):
        out["mates"] = [[ids[str(m[0])], ids[str(m[1])], *m[2:]] for m in meta["mates"]]
    stats = meta.get("statistics")
    if isinstance(stats, dict):  # the suite builder's reference answers name parts too
        stats = dict(stats)
        if isinstance(stats.get("geometric_sequence"), list):
            stats["geometric_sequence"] = [ids[str(p)] for p in stats["geometric_sequence"]]
        ref = stats.get("reference")
        if isinstance(ref, dict) and isinstance(ref.get("sequence"), list):
            stats["reference"] = {**ref, "sequence": [ids[str(p)] for p in ref["sequence"]]}
        out["statistics"] = stats
    if isinstance(meta.get("pair_min_dist_m"), dict):  # keys "a-b" (real assets)
        out["pair_min_dist_m"] = {"-".join(ids.get(x, x) for x in k.split("-")): v
                                  for k, v in meta["pair_min_dist_m"].items()}
    return out


def relabel_copy(src: str | Path, dst: str | Path, seed: int) -> dict[str, str]:
    """Copy the assembly in ``src`` to ``dst`` with shuffled ids; return old id -> new id.

    An existing ``dst`` made from the same source and seed is kept (resume).
    """
    src, dst = Path(src), Path(dst)
    meta_path = src / "assembly.json"
    meta = read_json(meta_path) if meta_path.exists() else {}
    files = _mesh_files(src, meta)
    if not files:
        raise ZapError("holds no part meshes to copy", path=src, fix="pass an assembly folder")
    ids = shuffled_ids(list(files), seed)
    stamp = {"source": str(src.resolve()), "seed": seed, "new_to_old": {v: k for k, v in ids.items()}}
    done = dst / "assembly.json"
    if done.exists() and json.loads(done.read_text(encoding="utf-8")).get("relabel") == stamp:
        return ids
    shutil.rmtree(dst, ignore_errors=True)
    dst.mkdir(parents=True)
    for old, path in files.items():
        shutil.copyfile(path, dst / f"{ids[old]}{path.suffix.lower()}")
    config = src / "config.json"
    if config.exists():
        data = read_json(config)
        states = data.get("final_state", data)
        remapped = {ids.get(str(k), str(k)): v for k, v in states.items()}
        (dst / "config.json").write_text(json.dumps(
            {**data, "final_state": remapped} if "final_state" in data else remapped), encoding="utf-8")
    new_meta = {**_remap_meta(meta, ids), "name": meta.get("name", src.name), "relabel": stamp}
    tmp = dst / "assembly.json.tmp"
    tmp.write_text(json.dumps(new_meta, indent=1), encoding="utf-8")
    tmp.replace(done)
    return ids
