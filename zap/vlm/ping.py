"""The smallest real request: one sentence and one 8x8 PNG, answered as JSON.

``zap vlm ping`` sends it to check a key, a base URL or a local server end to end
(images, structured output, usage reporting) before a long run depends on it.
"""

from __future__ import annotations

import io

from PIL import Image
from pydantic import BaseModel

from zap.vlm.heuristic import register_heuristic
from zap.vlm.messages import Message, VLMRequest

PING_COLOUR = ("red", (220, 30, 30))


class PingAnswer(BaseModel):
    ok: bool
    colour: str


def tiny_png(rgb: tuple[int, int, int] = PING_COLOUR[1], size: int = 8) -> bytes:
    buffer = io.BytesIO()
    Image.new("RGB", (size, size), rgb).save(buffer, format="PNG")
    return buffer.getvalue()


def ping_request() -> VLMRequest:
    name, rgb = PING_COLOUR
    return VLMRequest(
        task="ping",
        messages=[
            Message("system", "You are a connectivity check. Answer in JSON only."),
            Message(
                "user",
                'Reply with {"ok": true, "colour": "<the colour name of this square image>"}.',
                images=[tiny_png(rgb)],
            ),
        ],
        schema=PingAnswer,
        payload={"colour": name},
    )


def _heuristic_ping(request: VLMRequest) -> dict[str, object]:
    """Answers from the payload: the colour the image was drawn with."""
    return {"ok": True, "colour": (request.payload or {})["colour"]}


register_heuristic("ping", _heuristic_ping)
