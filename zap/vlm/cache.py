"""Record/replay cache of model replies in one SQLite file.

A reply is addressed by the SHA-256 of what determines it: backend, model, sampling
parameters, the answer schema, each message's role and text, and each image's hash.
The file holds reply text, token usage and a short prompt preview; no key or header
ever reaches it. Caching one *transport call* (not a whole ``complete()``) means a
replayed run goes through the same extraction, validation and repair steps as the
recorded one, so benchmark reruns are deterministic and free.
"""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from zap.errors import ZapError
from zap.vlm.messages import Message, Usage, VLMRequest
from zap.vlm.validation import json_schema_of

_SCHEMA = """
CREATE TABLE IF NOT EXISTS replies (
    key TEXT PRIMARY KEY,
    request_key TEXT NOT NULL,
    backend TEXT NOT NULL,
    model TEXT NOT NULL,
    task TEXT NOT NULL,
    preview TEXT NOT NULL,
    raw_text TEXT NOT NULL,
    input_tokens INTEGER NOT NULL,
    output_tokens INTEGER NOT NULL,
    latency_s REAL NOT NULL,
    created REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS replies_by_request ON replies (request_key);
"""


@dataclass(frozen=True)
class CachedReply:
    backend: str
    model: str
    raw_text: str
    usage: Usage
    latency_s: float


def request_key(messages: list[Message], request: VLMRequest) -> str:
    """Hash of everything a model sees: messages (images by hash), parameters, schema."""
    canonical: dict[str, Any] = {
        "messages": [
            {"role": m.role, "text": m.text, "images": [im.sha256 for im in m.image_parts]}
            for m in messages
        ],
        "temperature": request.temperature,
        "max_tokens": request.max_tokens,
        "seed": request.seed,
        "schema": json_schema_of(request.schema),
        "json": request.wants_json,
    }
    return _sha256(canonical)


def reply_key(backend: str, model: str, req_key: str) -> str:
    return _sha256({"backend": backend, "model": model, "request": req_key})


def preview(messages: list[Message], limit: int = 120) -> str:
    """The start of the last user text: enough to recognise a request in an error."""
    users = [m.text for m in messages if m.role == "user"] or [messages[-1].text]
    text = " ".join(users[-1].split())
    return text if len(text) <= limit else text[:limit] + "..."


class ResponseCache:
    """One SQLite file; safe to share between threads and processes (WAL, busy timeout)."""

    def __init__(self, path: str | Path, *, create: bool = True):
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise ZapError(
                "VLM cache file not found", path=self.path, fix="record one first with --cache"
            )
        self._lock = threading.Lock()
        self._pid = -1
        self._connection: sqlite3.Connection | None = None
        self._connect()

    def _connect(self) -> sqlite3.Connection:
        """The connection of this process: a forked benchmark worker opens its own."""
        if self._connection is not None and self._pid == os.getpid():
            return self._connection
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            db = sqlite3.connect(self.path, timeout=30.0, check_same_thread=False)
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)
        except (OSError, sqlite3.Error) as exc:
            raise ZapError(
                f"cannot open VLM cache: {exc}", path=self.path, fix="pass a writable .sqlite path"
            ) from exc
        self._connection, self._pid = db, os.getpid()
        return db

    def get(self, key: str) -> CachedReply | None:
        with self._lock:
            row = self._connect().execute(
                "SELECT backend, model, raw_text, input_tokens, output_tokens, latency_s"
                " FROM replies WHERE key = ?",
                (key,),
            ).fetchone()
        return _reply(row) if row else None

    def find(self, req_key: str) -> list[CachedReply]:
        """All replies to this request, whichever backend/model recorded them."""
        with self._lock:
            rows = self._connect().execute(
                "SELECT backend, model, raw_text, input_tokens, output_tokens, latency_s"
                " FROM replies WHERE request_key = ? ORDER BY created",
                (req_key,),
            ).fetchall()
        return [_reply(r) for r in rows]

    def put(
        self, key: str, req_key: str, task: str, prompt_preview: str, reply: CachedReply
    ) -> None:
        with self._lock, self._connect() as db:
            db.execute(
                "INSERT OR REPLACE INTO replies VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    req_key,
                    reply.backend,
                    reply.model,
                    task,
                    prompt_preview,
                    reply.raw_text,
                    reply.usage.input_tokens,
                    reply.usage.output_tokens,
                    reply.latency_s,
                    time.time(),
                ),
            )

    def __len__(self) -> int:
        with self._lock:
            return int(self._connect().execute("SELECT COUNT(*) FROM replies").fetchone()[0])

    def close(self) -> None:
        with self._lock:
            if self._connection is not None and self._pid == os.getpid():
                self._connection.close()
            self._connection = None


def _reply(row: tuple[Any, ...]) -> CachedReply:
    backend, model, raw_text, tokens_in, tokens_out, latency = row
    return CachedReply(backend, model, raw_text, Usage(tokens_in, tokens_out), latency)


def _sha256(obj: Any) -> str:
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()
