"""``zap vlm ping`` end to end, and the rule that keys never leave memory.

The secrets test runs a realistic session with a distinctive fake key - record to a
cache, replay, ping through the CLI, a hostile server that quotes the key back in its
error, a dumped call log - then greps every file written and everything printed or
logged. It first checks the key really reached the servers, so it cannot pass vacuously.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import pytest

from zap.cli.main import main
from zap.vlm import VLMError, get_backend, ping_request

from .vlm_servers import FAST_RETRY, ScriptedServer, Step, fail, reply, vlm_env  # noqa: F401

pytestmark = pytest.mark.usefixtures("vlm_env")
PONG = '{"ok": true, "colour": "red"}'
FAKE_KEY = "sk-zapFAKE-9f3b1c7e5d2a4b6c8e0f"


@pytest.mark.parametrize("protocol", ["openai", "gemini"])
def test_ping_against_local_server(protocol: str, monkeypatch, capsys) -> None:
    monkeypatch.setenv("OPENAI_API_KEY" if protocol == "openai" else "GEMINI_API_KEY", "k-1")
    with ScriptedServer(protocol, [fail(503), reply(f"Here you go: {PONG}")]) as server:
        code = main(["vlm", "ping", "--vlm", f"{protocol}:test-model@{server.url}"])
    out = capsys.readouterr().out
    assert code == 0
    assert f"backend  {protocol}:test-model@{server.url}" in out
    assert f"answer   {PONG}" in out
    assert "input +" in out and "output tokens" in out and "1 retry" in out
    assert "cost unknown" in out  # a local model is not priced as if it were a paid API
    assert len(server.received) == 2  # text + one image went over the wire
    last = json.dumps(server.received[-1].body)
    assert "Reply with" in last and ("image/png" in last)


def test_ping_gemini_base_url_from_environment(monkeypatch, capsys) -> None:
    with ScriptedServer("gemini", [reply(PONG)]) as server:
        monkeypatch.setenv("GEMINI_API_KEY", "k-2")
        monkeypatch.setenv("GEMINI_BASE_URL", server.url)
        assert main(["vlm", "ping", "--vlm", "gemini:gemini-2.5-flash"]) == 0
    out = capsys.readouterr().out
    assert f"gemini:gemini-2.5-flash@{server.url}" in out and "est. cost $" in out


def test_ping_heuristic_says_so(capsys) -> None:
    assert main(["vlm", "ping"]) == 0
    out = capsys.readouterr().out
    assert "backend  heuristic" in out and "no model was contacted" in out


def test_ping_failure_is_one_line_exit_2(capsys) -> None:
    with ScriptedServer("openai", then=fail(500)) as server:
        code = main(
            ["vlm", "ping", "--vlm", f"openai:m@{server.url}", "--vlm-retries", "0"]
        )
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert err.startswith("zap vlm: error: openai:m@") and "HTTP 500" in err


def test_api_key_env_flag(monkeypatch, capsys) -> None:
    assert main(["vlm", "ping", "--vlm", "openai:gpt-4o", "--api-key-env", "NOPE_KEY"]) == 2
    assert "NOPE_KEY" in capsys.readouterr().err
    monkeypatch.setenv("MY_LOCAL_KEY", "k-3")
    with ScriptedServer("openai", [reply(PONG)]) as server:
        spec = f"openai:m@{server.url}"
        assert main(["vlm", "ping", "--vlm", spec, "--api-key-env", "MY_LOCAL_KEY"]) == 0
    assert server.received[0].headers["authorization"] == "Bearer k-3"


def test_keys_never_written_printed_or_logged(tmp_path: Path, monkeypatch, capsys, caplog) -> None:
    caplog.set_level(logging.DEBUG)
    monkeypatch.setenv("OPENAI_API_KEY", FAKE_KEY)
    monkeypatch.setenv("GEMINI_API_KEY", FAKE_KEY)
    hostile = Step(status=401, echo_auth_in_error=True)
    errors: list[str] = []
    for protocol in ("openai", "gemini"):
        with ScriptedServer(protocol, [fail(429), reply(PONG), hostile]) as server:
            spec = f"{protocol}:m@{server.url}"
            cache = tmp_path / "cache" / f"{protocol}.sqlite"
            model = get_backend(spec, cache=cache, retry=FAST_RETRY)
            model.complete(ping_request())
            with pytest.raises(VLMError) as info:
                model.complete(dataclasses.replace(ping_request(), seed=1))  # a miss
            errors.append(str(info.value))
            (tmp_path / f"{protocol}-log.json").write_text(json.dumps(model.log.to_json()))
            assert main(["vlm", "ping", "--vlm", spec, "--cache", str(cache)]) == 0
            assert main(["vlm", "ping", "--vlm", f"replay:{cache}"]) == 0
        sent = [r.headers.get("authorization", r.headers.get("x-goog-api-key")) for r in server.received]
        assert any(FAKE_KEY in (s or "") for s in sent), "the key must really have been used"
    assert all("Incorrect API key provided" in e and "[redacted]" in e for e in errors)

    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert any(p.suffix == ".sqlite" for p in written)
    for path in written:
        assert FAKE_KEY.encode() not in path.read_bytes(), path
    captured = capsys.readouterr()
    for text in [captured.out, captured.err, caplog.text, *errors]:
        assert FAKE_KEY not in text
    for spec_text in (get_backend("openai:gpt-4o").spec, get_backend("gemini:g").spec):
        assert FAKE_KEY not in spec_text
