"""Contact sheets of a suite: one PNG per tier, a shaded thumbnail per assembly.

Thumbnails are orthographic ray casts (trimesh's embree intersector) from a
three-quarter view above the object, each part in its own colour with
Lambert shading, so a person can see in seconds what the suite holds.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image, ImageDraw
from rich.progress import Progress

from zap.assembly import Assembly, load_assembly
from zap.errors import ZapError

PALETTE = np.array([
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
    (174, 199, 232), (255, 187, 120), (152, 223, 138), (255, 152, 150), (197, 176, 213),
    (196, 156, 148), (247, 182, 210), (199, 199, 199), (219, 219, 141), (158, 218, 229),
], dtype=float)
VIEW = np.array([1.0, -1.4, 1.0]) / np.linalg.norm([1.0, -1.4, 1.0])
LIGHT = np.array([0.4, -0.6, 1.0]) / np.linalg.norm([0.4, -0.6, 1.0])


def render(assembly: Assembly, size: int = 200) -> Image.Image:
    """Orthographic view of the assembled object, parts coloured by id order."""
    meshes = list(assembly.parts.values())
    combined = trimesh.util.concatenate([p.mesh for p in meshes])
    owner = np.concatenate([np.full(len(p.mesh.faces), i) for i, p in enumerate(meshes)])
    centre = combined.bounds.mean(axis=0)
    radius = float(np.linalg.norm(combined.extents)) / 2 * 1.05
    right = np.cross(VIEW, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, VIEW)
    grid = (np.arange(size) + 0.5) / size * 2 - 1
    u, v = np.meshgrid(grid, -grid)
    origins = (centre + VIEW * radius * 3 + radius * (u[..., None] * right + v[..., None] * up))
    origins = origins.reshape(-1, 3)
    directions = np.tile(-VIEW, (len(origins), 1))
    hit = combined.ray.intersects_first(origins, directions)
    image = np.full((size * size, 3), 255.0)
    ok = hit >= 0
    normals = combined.face_normals[hit[ok]]
    normals *= np.where((normals @ VIEW) < 0, -1.0, 1.0)[:, None]  # face the camera
    shade = 0.35 + 0.65 * np.clip(normals @ LIGHT, 0.0, 1.0)
    image[ok] = PALETTE[owner[hit[ok]] % len(PALETTE)] * shade[:, None]
    return Image.fromarray(image.reshape(size, size, 3).astype(np.uint8))


def contact_sheet(items: list[tuple[str, Image.Image]], columns: int = 10) -> Image.Image:
    """Thumbnails on a grid with a caption under each."""
    size = items[0][1].size[0]
    rows = -(-len(items) // columns)
    sheet = Image.new("RGB", (columns * size, rows * (size + 16)), "white")
    draw = ImageDraw.Draw(sheet)
    for k, (caption, thumb) in enumerate(items):
        x, y = (k % columns) * size, (k // columns) * (size + 16)
        sheet.paste(thumb, (x, y))
        draw.text((x + 4, y + size + 2), caption, fill=(0, 0, 0))
    return sheet


def gallery(suite_dir: str | Path, out_dir: str | Path | None = None, size: int = 200,
            progress: bool = True) -> list[Path]:
    """Render ``gallery_<tier>.png`` for every tier listed in ``suite.json``."""
    root = Path(suite_dir)
    index = root / "suite.json"
    if not index.exists():
        raise ZapError("no suite.json here", path=root,
                       fix="run 'zap bench build --out DIR' first, or pass the suite folder")
    entries = json.loads(index.read_text(encoding="utf-8")).get("assemblies", [])
    if not entries:
        raise ZapError("suite.json lists no assemblies", path=index, fix="rebuild the suite")
    target = Path(out_dir) if out_dir else root
    target.mkdir(parents=True, exist_ok=True)
    by_tier: dict[str, list[tuple[str, Image.Image]]] = {}
    with Progress(disable=not progress) as bar:
        task = bar.add_task("gallery", total=len(entries))
        for e in entries:
            folder = Path(e["path"]) if Path(e["path"]).is_absolute() else root / e["path"]
            thumb = render(load_assembly(folder), size)
            caption = f"{Path(e['path']).name[:3]} {e['family']} {e['n_parts']}p"
            by_tier.setdefault(str(e.get("tier")), []).append((caption, thumb))
            bar.advance(task)
    written = []
    for tier, items in by_tier.items():
        path = target / f"gallery_{tier}.png"
        contact_sheet(items).save(path)
        written.append(path)
    return written
