"""The OpenAI and Gemini backends against real local servers speaking each protocol.

Every scenario the issue asks for runs against both protocols through the official
clients: a clean structured answer, an answer in a code fence with chatter, malformed
JSON then a repair, 429s then success, a reply slower than the timeout, a 500 forever,
and wrong part ids caught by the caller's validator.
"""

from __future__ import annotations

import base64
import json

import pytest
from pydantic import BaseModel

from zap.vlm import (
    Message,
    RetryPolicy,
    VLMError,
    VLMInvalidAnswer,
    VLMRequest,
    VLMUnavailable,
    get_backend,
    ping_request,
)

from .vlm_servers import FAST_RETRY, ScriptedServer, fail, reply, vlm_env  # noqa: F401

pytestmark = pytest.mark.usefixtures("vlm_env")
PROTOCOLS = ["openai", "gemini"]
PNG = ping_request().messages[1].image_parts[0].data


class NextPart(BaseModel):
    part_id: str
    reason: str


PARTS = {"base", "leg_1", "leg_2", "seat"}


def known_parts(answer: dict) -> None:
    if answer["part_id"] not in PARTS:
        raise ValueError(f"unknown part id {answer['part_id']!r}; choose one of {sorted(PARTS)}")


def propose(validate=None) -> VLMRequest:
    return VLMRequest(
        task="propose_next",
        messages=[
            Message("system", "You plan assemblies."),
            Message("user", "Which part goes next?", images=[PNG]),
        ],
        schema=NextPart,
        validate=validate,
    )


def backend(protocol: str, server: ScriptedServer, **kwargs):
    kwargs.setdefault("retry", FAST_RETRY)
    return get_backend(f"{protocol}:test-model@{server.url}", api_key="local-key", **kwargs)


def good(part: str = "base") -> str:
    return json.dumps({"part_id": part, "reason": "it supports the rest"})


def sent_texts(protocol: str, body: dict) -> list[str]:
    """All message texts of a request body, in order, whatever the protocol."""
    if protocol == "openai":
        out = []
        for m in body["messages"]:
            content = m["content"]
            out += [content] if isinstance(content, str) else [
                c["text"] for c in content if c["type"] == "text"
            ]
        return out
    return [p["text"] for c in body["contents"] for p in c["parts"] if "text" in p]


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_structured_answer_sends_image_schema_and_parameters(protocol: str) -> None:
    with ScriptedServer(protocol, [reply(good())]) as server:
        model = backend(protocol, server)
        answer = model.complete(propose())
    assert answer.parsed == {"part_id": "base", "reason": "it supports the rest"}
    assert (answer.backend, answer.model) == (protocol, "test-model")
    assert answer.usage.input_tokens > 0 and answer.usage.output_tokens > 0
    assert (answer.retries, answer.repaired, answer.cached) == (0, False, False)
    assert answer.latency_s > 0
    (request,) = server.received
    body = request.body
    if protocol == "openai":
        assert request.headers["authorization"] == "Bearer local-key"
        assert body["model"] == "test-model" and body["temperature"] == 0.1
        assert body["response_format"]["type"] == "json_schema"
        assert body["response_format"]["json_schema"]["schema"] == NextPart.model_json_schema()
        image = body["messages"][1]["content"][1]["image_url"]["url"]
        assert image == "data:image/png;base64," + base64.b64encode(PNG).decode()
        assert body["messages"][0] == {"role": "system", "content": "You plan assemblies."}
    else:
        assert request.headers["x-goog-api-key"] == "local-key"
        assert request.path.endswith("/models/test-model:generateContent")
        config = body["generationConfig"]
        assert config["temperature"] == 0.1
        assert config["responseMimeType"] == "application/json"
        assert config["responseJsonSchema"] == NextPart.model_json_schema()
        assert body["systemInstruction"]["parts"][0]["text"] == "You plan assemblies."
        inline = body["contents"][0]["parts"][1]["inlineData"]
        assert base64.b64decode(inline["data"]) == PNG
    assert model.log.calls == 1 and model.log.retries == 0


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_answer_in_code_fence_with_chatter(protocol: str) -> None:
    text = f"Let me think step by step.\n```json\n{good('seat')}\n```\nThe seat rests on the legs."
    with ScriptedServer(protocol, [reply(text)]) as server:
        answer = backend(protocol, server).complete(propose())
    assert answer.parsed["part_id"] == "seat"
    assert answer.raw_text == text and not answer.repaired


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_malformed_json_then_good_repair(protocol: str) -> None:
    broken = '{"part_id": "base", "reason": "supports'
    with ScriptedServer(protocol, [reply(broken), reply(good())]) as server:
        answer = backend(protocol, server).complete(propose())
    assert answer.parsed["part_id"] == "base"
    assert answer.repaired and answer.retries == 0
    first, second = server.received
    texts = sent_texts(protocol, second.body)
    assert broken in texts  # the model sees its own answer ...
    assert any("could not be used" in t and "JSON" in t for t in texts)  # ... and why it failed
    assert len(texts) == len(sent_texts(protocol, first.body)) + 2


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_429_twice_then_success(protocol: str) -> None:
    with ScriptedServer(protocol, [fail(429), fail(429), reply(good())]) as server:
        model = backend(protocol, server)
        answer = model.complete(propose())
    assert answer.parsed["part_id"] == "base"
    assert answer.retries == 2 and len(server.received) == 3
    assert model.log.totals()["retries"] == 2


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_reply_slower_than_timeout_is_retried(protocol: str) -> None:
    with ScriptedServer(protocol, [reply(good(), delay_s=1.0), reply(good("seat"))]) as server:
        answer = backend(protocol, server, timeout=0.3).complete(propose())
    assert answer.parsed["part_id"] == "seat"  # the slow reply was abandoned, not waited for
    assert answer.retries == 1 and answer.latency_s < 1.0


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_slow_forever_fails_cleanly_with_timeout(protocol: str) -> None:
    with ScriptedServer(protocol, then=reply(good(), delay_s=0.8)) as server:
        model = backend(protocol, server, timeout=0.2, retry=RetryPolicy(1, 0.001, 0.001, 0))
        with pytest.raises(VLMUnavailable, match="2 attempts: timed out after 0.2 s"):
            model.complete(propose())


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_500_forever_is_bounded(protocol: str) -> None:
    with ScriptedServer(protocol, then=fail(500)) as server:
        model = backend(protocol, server)
        with pytest.raises(VLMUnavailable, match="no answer after 4 attempts: HTTP 500") as info:
            model.complete(propose())
    assert len(server.received) == FAST_RETRY.max_retries + 1  # our retries only, none hidden
    assert info.value.retries == 3
    assert "\n" not in str(info.value)
    (record,) = model.log.records
    assert not record.ok and record.retries == 3 and "HTTP 500" in record.error


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_wrong_part_id_is_repaired_with_the_validator_message(protocol: str) -> None:
    with ScriptedServer(protocol, [reply(good("wheel")), reply(good("leg_1"))]) as server:
        answer = backend(protocol, server).complete(propose(validate=known_parts))
    assert answer.parsed["part_id"] == "leg_1" and answer.repaired
    repair = sent_texts(protocol, server.received[1].body)[-1]
    assert "unknown part id 'wheel'" in repair and "leg_1" in repair


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_wrong_part_id_twice_raises_typed_failure(protocol: str) -> None:
    with ScriptedServer(protocol, [reply(good("wheel")), reply(good("roof"))]) as server:
        model = backend(protocol, server)
        with pytest.raises(VLMInvalidAnswer) as info:
            model.complete(propose(validate=known_parts))
    failure = info.value
    assert failure.task == "propose_next" and failure.repaired
    assert "roof" in failure.error and "roof" in failure.raw_text
    assert failure.usage.output_tokens > 0
    assert len(server.received) == 2  # exactly one repair round-trip
    assert model.log.totals()["failures"] == 1


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_schema_rejected_downgrades_to_plain_json(protocol: str) -> None:
    script = [fail(400, "response_format json_schema is not supported"), reply(good()),
              reply(good("seat"))]
    with ScriptedServer(protocol, script) as server:
        model = backend(protocol, server)
        assert model.complete(propose()).parsed["part_id"] == "base"
        assert model.complete(propose()).parsed["part_id"] == "seat"
    rejected, downgraded, remembered = (r.body for r in server.received)
    if protocol == "openai":
        assert rejected["response_format"]["type"] == "json_schema"
        assert downgraded["response_format"] == {"type": "json_object"}
        assert remembered["response_format"] == {"type": "json_object"}
    else:
        assert "responseJsonSchema" in rejected["generationConfig"]
        assert "responseJsonSchema" not in downgraded["generationConfig"]
        assert downgraded["generationConfig"]["responseMimeType"] == "application/json"
    assert '"part_id"' in sent_texts(protocol, downgraded)[-1]  # schema moved into the prompt


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_other_bad_requests_keep_structured_output(protocol: str) -> None:
    script = [fail(400, "max_tokens is too large"), reply(good())]
    with ScriptedServer(protocol, script) as server:
        model = backend(protocol, server)
        with pytest.raises(VLMError, match="HTTP 400.*max_tokens is too large"):
            model.complete(propose())
        assert model.complete(propose()).parsed["part_id"] == "base"
    assert len(server.received) == 2
    if protocol == "openai":
        assert server.received[1].body["response_format"]["type"] == "json_schema"
    else:
        assert "responseJsonSchema" in server.received[1].body["generationConfig"]


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_bad_key_is_not_retried(protocol: str) -> None:
    with (
        ScriptedServer(protocol, then=fail(401)) as server,
        pytest.raises(VLMError, match="HTTP 401") as info,
    ):
        backend(protocol, server).complete(propose())
    assert len(server.received) == 1
    assert "API_KEY" in str(info.value)


def test_unreachable_server_is_a_connection_failure() -> None:
    with ScriptedServer("openai") as server:
        url = server.url
    model = get_backend(f"openai:m@{url}", retry=RetryPolicy(1, 0.001, 0.001, 0))
    with pytest.raises(VLMUnavailable, match="2 attempts: connection error"):
        model.complete(propose())


def test_free_text_request_is_not_repaired() -> None:
    request = VLMRequest(task="describe", messages=[Message("user", "Describe the scene.")])
    with ScriptedServer("openai", [reply("A red square.")]) as server:
        answer = backend("openai", server).complete(request)
    assert answer.parsed is None and answer.raw_text == "A red square."
    assert "response_format" not in server.received[0].body
