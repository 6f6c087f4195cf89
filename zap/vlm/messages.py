"""What a caller asks a model and what comes back, independent of any provider.

The parser and planner build a :class:`VLMRequest` once and every backend (OpenAI,
Gemini, heuristic, replay) answers it with a :class:`VLMAnswer`, so switching models
is a spec string, not a code change. ``payload`` carries the structured data the prompt
was made from: real models never see it, the offline heuristic answers from it.
"""

from __future__ import annotations

import base64
import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

from pydantic import BaseModel

Role = Literal["system", "user", "assistant"]
Schema = type[BaseModel] | dict[str, Any] | None
Validator = Callable[[Any], None]


@dataclass(frozen=True)
class ImagePart:
    """One image of a message; PNG unless told otherwise."""

    data: bytes
    mime_type: str = "image/png"

    @property
    def sha256(self) -> str:
        """Content hash: the cache addresses images by it, never by their bytes."""
        return hashlib.sha256(self.data).hexdigest()

    @property
    def base64(self) -> str:
        return base64.b64encode(self.data).decode("ascii")

    @property
    def data_url(self) -> str:
        """The form OpenAI-compatible servers accept for inline images."""
        return f"data:{self.mime_type};base64,{self.base64}"


@dataclass(frozen=True)
class Message:
    """A chat turn: text plus, for user turns, images (PNG bytes or :class:`ImagePart`)."""

    role: Role
    text: str = ""
    images: Sequence[ImagePart | bytes] = ()

    def __post_init__(self) -> None:
        if self.role not in get_args(Role):
            raise ValueError(f"message role must be one of {get_args(Role)}, not {self.role!r}")
        parts = tuple(im if isinstance(im, ImagePart) else ImagePart(bytes(im)) for im in self.images)
        if parts and self.role != "user":
            raise ValueError("only user messages carry images (every provider accepts them there)")
        object.__setattr__(self, "images", parts)

    @property
    def image_parts(self) -> tuple[ImagePart, ...]:
        return tuple(self.images)  # type: ignore[arg-type]  # normalised in __post_init__


@dataclass
class VLMRequest:
    """One question to a model.

    ``schema`` (a pydantic model class or a JSON-schema dict) is sent to servers that
    support structured output and always used to validate the answer. ``validate`` is
    the caller's own check (e.g. "every part id exists"); it raises ``ValueError`` and
    its message is shown to the model in the single repair round-trip.
    """

    task: str
    messages: list[Message]
    schema: Schema = None
    temperature: float = 0.1
    max_tokens: int = 4096
    seed: int | None = None
    payload: dict[str, Any] | None = None
    validate: Validator | None = None

    def __post_init__(self) -> None:
        if not self.messages:
            raise ValueError("a VLMRequest needs at least one message")

    @property
    def wants_json(self) -> bool:
        """Whether the answer must be JSON (and may therefore be repaired)."""
        return self.schema is not None or self.validate is not None


@dataclass(frozen=True)
class Usage:
    input_tokens: int = 0
    output_tokens: int = 0

    def __add__(self, other: Usage) -> Usage:
        return Usage(
            self.input_tokens + other.input_tokens, self.output_tokens + other.output_tokens
        )


@dataclass(frozen=True)
class VLMAnswer:
    """The validated answer plus everything needed to account for it."""

    parsed: dict[str, Any] | list[Any] | None
    raw_text: str
    usage: Usage = field(default_factory=Usage)
    latency_s: float = 0.0
    backend: str = ""
    model: str = ""
    retries: int = 0
    repaired: bool = False
    cached: bool = False
    cost_usd: float | None = None
