"""Typed failures of a model call, so callers can tell "no answer" from "bad answer".

All derive from :class:`zap.errors.ZapError`, so the CLI prints them as one line; the
planner catches :class:`VLMInvalidAnswer` (and :class:`VLMError` in general) to fall
back to its heuristic and record why.
"""

from __future__ import annotations

from zap.errors import ZapError
from zap.vlm.messages import Usage


class VLMError(ZapError):
    """The backend could not produce an answer (server down, bad key, cache miss...)."""

    def __init__(self, message: str, *, fix: str | None = None, retries: int = 0):
        super().__init__(message, fix=fix)
        self.retries = retries


class VLMUnavailable(VLMError):
    """Transient failures (429, 5xx, timeouts, connection errors) outlasted the retries."""


class VLMCacheMiss(VLMError):
    """Replay mode met a request the cache does not hold; it never calls a model."""


class VLMInvalidAnswer(VLMError):
    """The model answered, but the answer failed validation even after one repair."""

    def __init__(
        self,
        message: str,
        *,
        task: str,
        raw_text: str,
        error: str,
        usage: Usage,
        retries: int,
        repaired: bool,
    ):
        super().__init__(message, fix="the caller falls back to its heuristic", retries=retries)
        self.task = task
        self.raw_text = raw_text
        self.error = error
        self.usage = usage
        self.repaired = repaired
