"""The picture a person checks first: the three views side by side, instances outlined and named."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from scipy import ndimage

HEADER_PX = 44


def outlines(labels: np.ndarray) -> np.ndarray:
    """Pixels on the border of an instance (two pixels wide, so it shows when scaled down)."""
    edge = np.zeros(labels.shape, dtype=bool)
    edge[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    edge[1:, :] |= labels[1:, :] != labels[:-1, :]
    return ndimage.binary_dilation(edge) & ndimage.binary_dilation(labels > 0)


def label_anchor(mask: np.ndarray) -> tuple[int, int]:
    """The pixel deepest inside the mask, so the label sits on the part, not beside it."""
    ys, xs = np.nonzero(mask)
    y0, x0 = ys.min(), xs.min()
    window = mask[y0:ys.max() + 1, x0:xs.max() + 1]
    dist = ndimage.distance_transform_edt(np.pad(window, 1))[1:-1, 1:-1]
    y, x = np.unravel_index(int(np.argmax(dist)), window.shape)
    return int(x0 + x), int(y0 + y)


def contact_sheet(rgb: dict[str, np.ndarray], labels: dict[str, np.ndarray], names: list[str],
                  title: str, subtitle: str = "") -> Image.Image:
    """Views left to right; ``names[k - 1]`` labels instance k; unmatched names print red."""
    views = list(rgb)
    h = max(image.shape[0] for image in rgb.values())
    w = sum(image.shape[1] for image in rgb.values())
    sheet = Image.new("RGB", (w, h + HEADER_PX), (20, 20, 24))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=15)
    small = ImageFont.load_default(size=12)
    draw.text((8, 4), title, fill=(240, 240, 240), font=font)
    draw.text((8, 24), subtitle, fill=(190, 190, 190), font=small)
    x_off = 0
    for view in views:
        image = rgb[view].copy()
        image[outlines(labels[view])] = (255, 255, 255)
        sheet.paste(Image.fromarray(image), (x_off, HEADER_PX))
        draw.text((x_off + 6, HEADER_PX + 4), view, fill=(255, 255, 255), font=font)
        for k, name in enumerate(names, start=1):
            mask = labels[view] == k
            if not mask.any():
                continue
            x, y = label_anchor(mask)
            box = draw.textbbox((0, 0), name, font=small)
            tw, th = box[2] - box[0], box[3] - box[1]
            ys, xs = np.nonzero(mask)
            if xs.max() - xs.min() < tw or ys.max() - ys.min() < 2 * th:  # too small to cover
                y = int(ys.min()) - th // 2 - 6
            x0, y0 = x_off + x - tw // 2 - 2, HEADER_PX + max(0, y - th // 2 - 2)
            draw.rectangle((x0, y0, x0 + tw + 4, y0 + th + 5), fill=(0, 0, 0))
            colour = (255, 90, 90) if name.startswith("unmatched") else (255, 255, 255)
            draw.text((x0 + 2, y0 + 1), name, fill=colour, font=small)
        x_off += rgb[view].shape[1]
    return sheet
