"""Record/replay: a recorded run replays offline, identically, for free; misses are named."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from pydantic import BaseModel

from zap.errors import ZapError
from zap.vlm import (
    Message,
    ResponseCache,
    VLMCacheMiss,
    VLMError,
    VLMRequest,
    get_backend,
    ping_request,
)

from .vlm_servers import FAST_RETRY, ScriptedServer, reply, vlm_env  # noqa: F401

pytestmark = pytest.mark.usefixtures("vlm_env")


class Pick(BaseModel):
    part_id: str


def pick(image: bytes = b"\x89PNG-a", temperature: float = 0.1) -> VLMRequest:
    return VLMRequest(
        task="propose_next",
        messages=[Message("user", "Which part next?", images=[image])],
        schema=Pick,
        temperature=temperature,
    )


def dead_url() -> str:
    """A URL where nothing listens: a replay that tried to call would fail loudly."""
    with ScriptedServer("openai") as server:
        return server.url


def record(tmp_path: Path, script: list) -> tuple[Path, ScriptedServer]:
    cache = tmp_path / "replies.sqlite"
    with ScriptedServer("openai", script) as server:
        model = get_backend(f"openai:m@{server.url}", cache=cache, retry=FAST_RETRY)
        assert model.cache_mode == "record"
        model.complete(pick())
    return cache, server


def test_record_then_replay_is_identical_and_free(tmp_path: Path) -> None:
    cache, server = record(tmp_path, [reply('junk {"part_id": 7}'), reply('{"part_id": "seat"}')])
    assert len(server.received) == 2  # the bad answer and its repair were both recorded
    for spec in (f"openai:m@{dead_url()}", f"replay:{cache}"):
        kwargs = {"cache": cache, "cache_mode": "replay"} if spec.startswith("openai") else {}
        model = get_backend(spec, **kwargs)
        answer = model.complete(pick())
        assert answer.parsed == {"part_id": "seat"}
        assert answer.cached and answer.repaired and answer.cost_usd == 0.0
        assert (answer.backend, answer.model) == ("openai", "m")  # provenance survives replay
        assert model.log.totals()["cached"] == 1


def test_record_mode_reuses_hits_without_calling(tmp_path: Path) -> None:
    cache = tmp_path / "replies.sqlite"
    with ScriptedServer("openai", [reply('{"part_id": "a"}')]) as server:
        model = get_backend(f"openai:m@{server.url}", cache=cache, retry=FAST_RETRY)
        first, second = model.complete(pick()), model.complete(pick())
    assert len(server.received) == 1
    assert not first.cached and second.cached and second.parsed == first.parsed


@pytest.mark.parametrize("changed", [pick(image=b"\x89PNG-b"), pick(temperature=0.7)])
def test_key_covers_images_and_parameters(tmp_path: Path, changed: VLMRequest) -> None:
    cache, _ = record(tmp_path, [reply('{"part_id": "a"}')])
    with pytest.raises(VLMCacheMiss, match="task 'propose_next'.*Which part next"):
        get_backend(f"replay:{cache}").complete(changed)


def test_key_covers_backend_and_model(tmp_path: Path) -> None:
    cache, _ = record(tmp_path, [reply('{"part_id": "a"}')])
    other = get_backend(f"openai:other-model@{dead_url()}", cache=cache, cache_mode="replay")
    with pytest.raises(VLMCacheMiss, match="openai:other-model"):
        other.complete(pick())


def test_replay_needs_no_key_and_never_builds_a_client(tmp_path: Path) -> None:
    cache, _ = record(tmp_path, [reply('{"part_id": "a"}')])
    model = get_backend("openai:m", cache=cache, cache_mode="replay")  # no OPENAI_API_KEY set
    with pytest.raises(VLMCacheMiss):
        model.complete(ping_request())


def test_replay_refuses_ambiguous_recordings(tmp_path: Path) -> None:
    cache = tmp_path / "replies.sqlite"
    for model_name in ("m1", "m2"):
        with ScriptedServer("gemini", [reply('{"part_id": "x"}')]) as server:
            get_backend(f"gemini:{model_name}@{server.url}", api_key="k", cache=cache).complete(
                pick()
            )
    with pytest.raises(VLMError, match="recorded by gemini:m1, gemini:m2"):
        get_backend(f"replay:{cache}").complete(pick())


def test_cache_stores_text_and_hashes_only(tmp_path: Path) -> None:
    cache, _ = record(tmp_path, [reply('{"part_id": "a"}')])
    rows = sqlite3.connect(cache).execute("SELECT * FROM replies").fetchall()
    assert len(rows) == 1
    dumped = json.dumps(rows)
    assert "PNG-a" not in dumped and '{\\"part_id\\": \\"a\\"}' in dumped
    assert len(ResponseCache(cache)) == 1


def test_heuristic_bypasses_the_cache(tmp_path: Path) -> None:
    cache = tmp_path / "replies.sqlite"
    answer = get_backend("heuristic", cache=cache).complete(ping_request())
    assert not answer.cached and len(ResponseCache(cache)) == 0


def test_bad_cache_settings_are_user_errors(tmp_path: Path) -> None:
    with pytest.raises(ZapError, match="not found"):
        get_backend(f"replay:{tmp_path / 'missing.sqlite'}")
    with pytest.raises(ZapError, match="needs a cache file"):
        get_backend("heuristic", cache_mode="replay")
    with pytest.raises(ZapError, match="unknown cache mode"):
        get_backend("heuristic", cache=tmp_path / "c.sqlite", cache_mode="sometimes")  # type: ignore[arg-type]
