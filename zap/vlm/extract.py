"""Finds the JSON in what a model actually says.

Models wrap answers in code fences, lead with chatter and trail with explanations.
:func:`json_candidates` yields every plausible JSON value in reading order so that the
validator can take the first one that fits the schema.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any

_FENCE = re.compile(r"```[ \t]*(?:json|JSON)?[ \t]*\n?(.*?)```", re.DOTALL)
_MAX_STARTS = 64  # bound the scan: a long chatty reply must not cost quadratic time

_decoder = json.JSONDecoder()


def json_candidates(text: str) -> Iterator[Any]:
    """Yield JSON objects/arrays found in ``text``: fenced blocks first, then bare ones."""
    seen: list[Any] = []
    for block in [m.group(1) for m in _FENCE.finditer(text)] + [text]:
        for value in _scan(block):
            if value not in seen:
                seen.append(value)
                yield value


def _scan(text: str) -> Iterator[Any]:
    starts = [i for i, ch in enumerate(text) if ch in "{["][:_MAX_STARTS]
    end = -1
    for start in starts:
        if start < end:
            continue  # inside a value already yielded
        try:
            value, stop = _decoder.raw_decode(text, start)
        except json.JSONDecodeError:
            continue
        end = stop
        yield value
