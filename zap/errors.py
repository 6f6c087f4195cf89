"""Errors that the user caused and can fix.

Every :class:`ZapError` carries a one-line message naming the offending file and
what to do; the CLI prints it without a traceback and exits with code 2.
"""

from __future__ import annotations

from pathlib import Path


class ZapError(Exception):
    """A user-facing error: bad input, missing file, unusable configuration."""

    def __init__(self, message: str, *, path: str | Path | None = None, fix: str | None = None):
        self.path = Path(path) if path is not None else None
        self.fix = fix
        text = message
        if path is not None:
            text = f"{path}: {message}"
        if fix:
            text = f"{text} ({fix})"
        super().__init__(text.replace("\n", " "))
