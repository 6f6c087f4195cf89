"""PNG reading and writing for the RGB-D files: uint8 RGB, uint16 millimetre depth, 0/255 masks.

Reads turn the usual ways a file can be wrong (missing, wrong bit depth, wrong
channel count) into one-line :class:`ZapError` messages naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from zap.errors import ZapError
from zap.perception.camera import DEPTH_SCALE

PNG_LEVEL = 3  # zlib level: about 3x faster to write than the default 6, files ~10 % larger


def _open(path: Path) -> Image.Image:
    if not path.exists():
        raise ZapError("image is missing", path=path, fix="write it, or rerun `zap observe`")
    try:
        image = Image.open(path)
        image.load()
    except (UnidentifiedImageError, OSError) as exc:
        raise ZapError(f"cannot read image ({exc.__class__.__name__})", path=path,
                       fix="save it as PNG") from None
    return image


def write_rgb(path: Path, rgb: np.ndarray) -> None:
    image = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB")
    image.save(path, compress_level=PNG_LEVEL)


def read_rgb(path: Path) -> np.ndarray:
    return np.asarray(_open(path).convert("RGB"), dtype=np.uint8)


def write_depth(path: Path, depth_m: np.ndarray, scale: float = DEPTH_SCALE) -> None:
    """Depth in metres to a uint16 PNG of ``scale`` units per metre (millimetres by default)."""
    units = np.clip(np.round(depth_m * scale), 0, 65535).astype(np.uint16)
    Image.fromarray(units).save(path, compress_level=PNG_LEVEL)


def read_depth(path: Path, scale: float = DEPTH_SCALE) -> np.ndarray:
    """Metres as float32, 0 where the sensor had no data."""
    image = _open(path)
    if image.mode not in ("I;16", "I;16B", "I"):
        raise ZapError(f"depth must be a 16-bit single-channel PNG, found mode {image.mode}",
                       path=path, fix="write depth as uint16 millimetres")
    return (np.asarray(image).astype(np.float64) / scale).astype(np.float32)


def write_labels(path: Path, labels: np.ndarray) -> None:
    image = Image.fromarray(np.ascontiguousarray(labels, dtype=np.uint16))
    image.save(path, compress_level=PNG_LEVEL)


def write_mask(path: Path, mask: np.ndarray) -> None:
    Image.fromarray(np.where(mask, 255, 0).astype(np.uint8), "L").save(path, compress_level=PNG_LEVEL)


def read_mask(path: Path) -> np.ndarray:
    return np.asarray(_open(path).convert("L")) > 127
