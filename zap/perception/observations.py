"""Part-centric three-view observations: what the parser is allowed to see, on disk and in memory.

The on-disk layout is a contract with ``zap.parser`` (documented in
``docs/perception.md``). :meth:`ObservationSet.load` reads only
``observations.json``, ``cameras.json`` and ``parts/``: never ``twin.json``,
meshes or ``assembly.json``, so whatever is loaded is zero-shot by construction.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from zap.errors import ZapError
from zap.perception.camera import CameraRig
from zap.perception.images import (
    read_depth,
    read_mask,
    read_rgb,
    write_depth,
    write_mask,
    write_rgb,
)

FORMAT = "zap.observations/1"
TABLE_FRAME = "table, metres, z up"


@dataclass
class ViewCrop:
    """One part in one view. ``bbox`` is the crop window (x0, y0, x1, y1) in the full image,
    end-exclusive, so ``rgb == full_rgb[y0:y1, x0:x1]``."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, 0 = no data
    mask: np.ndarray  # (H, W) bool
    bbox: tuple[int, int, int, int]

    @property
    def visible_px(self) -> int:
        return int(self.mask.sum())


@dataclass
class PartObservation:
    """Everything seen of one part: crops in the views where it is visible, fused points."""

    id: str
    points: np.ndarray  # (N, 3) float32, table frame, metres
    views: dict[str, ViewCrop] = field(default_factory=dict)


@dataclass
class ObservationSet:
    assembly_name: str
    goal: str | None
    views: list[str]
    cameras: CameraRig
    parts: dict[str, PartObservation]
    table_plane: np.ndarray  # (4,) a, b, c, d of the fitted table plane, unit normal up
    segmentation: dict = field(default_factory=dict)

    def save(self, out_dir: Path) -> None:
        """Write ``observations.json``, ``cameras.json`` and ``parts/<id>/``."""
        out_dir.mkdir(parents=True, exist_ok=True)
        self.cameras.save(out_dir / "cameras.json")
        entries = []
        for pid, part in self.parts.items():
            folder = out_dir / "parts" / pid
            folder.mkdir(parents=True, exist_ok=True)
            views = {}
            for view, crop in part.views.items():
                names = {k: f"parts/{pid}/{view}_{k}.png" for k in ("rgb", "depth", "mask")}
                write_rgb(out_dir / names["rgb"], crop.rgb)
                write_depth(out_dir / names["depth"], crop.depth, self.cameras[view].depth_scale)
                write_mask(out_dir / names["mask"], crop.mask)
                views[view] = {**names, "bbox": list(crop.bbox), "visible_px": crop.visible_px}
            np.save(folder / "points.npy", part.points.astype(np.float32))
            entries.append({"id": pid, "views": views, "points": f"parts/{pid}/points.npy",
                            "n_points": len(part.points)})
        doc = {"format": FORMAT, "assembly": self.assembly_name, "goal": self.goal,
               "views": self.views,
               "table": {"plane": [float(x) for x in self.table_plane], "frame": TABLE_FRAME},
               "parts": entries, "segmentation": self.segmentation}
        (out_dir / "observations.json").write_text(json.dumps(doc, indent=1))

    @classmethod
    def load(cls, out_dir: str | Path) -> ObservationSet:
        """Read a folder written by ``zap observe``; errors name the file and the fix."""
        root = Path(out_dir)
        path = root / "observations.json"
        if not path.exists():
            raise ZapError("observations.json is missing", path=path,
                           fix="run `zap observe ASSEMBLY --out DIR` first")
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ZapError(f"not valid JSON ({exc.__class__.__name__})", path=path,
                           fix="rerun `zap observe`") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            found = doc.get("format") if isinstance(doc, dict) else None
            raise ZapError(f"format is {found!r}, expected {FORMAT!r}", path=path,
                           fix="rerun `zap observe` with this version of zap")
        cameras = CameraRig.load(root / "cameras.json")
        parts = {}
        for entry in doc["parts"]:
            views = {}
            for view, files in entry["views"].items():
                scale = cameras[view].depth_scale
                views[view] = ViewCrop(read_rgb(root / files["rgb"]),
                                       read_depth(root / files["depth"], scale),
                                       read_mask(root / files["mask"]),
                                       tuple(int(x) for x in files["bbox"]))
            points_path = root / entry["points"]
            if not points_path.exists():
                raise ZapError("point cloud is missing", path=points_path,
                               fix="rerun `zap observe`")
            parts[entry["id"]] = PartObservation(entry["id"], np.load(points_path), views)
        return cls(doc["assembly"], doc.get("goal"), list(doc["views"]), cameras, parts,
                   np.asarray(doc["table"]["plane"], dtype=float), doc.get("segmentation", {}))
