"""The llm backend against a real HTTP server on 127.0.0.1 that answers with recorded completions.

The server (``http.server`` in a thread, ephemeral port) plays an OpenAI-compatible endpoint:
it records every request and answers each step from ``tests/data/llm_completions.json``, or
with malformed JSON, a delay past the client's timeout, HTTP 400 for a response_format it
"does not support", or HTTP 500, as a test scripts it.
"""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from tailor_warp.cli import main
from tailor_warp.errors import InvalidParameterError
from tailor_warp.parse import parse_prompt
from tailor_warp.parse.llm import ChatClient, LLMError, llm_options, prompt_template

RECORDED = json.loads((Path(__file__).parent / "data" / "llm_completions.json").read_text())
PROMPT = RECORDED["prompt"]
STEPS = ("decompose", "body", "hair", "garments", "matching")


class Endpoint:
    """A chat-completions server; ``respond(step, request, n)`` returns (status, content, delay_s)."""

    def __init__(self, respond):
        self.requests: list[dict] = []
        self.respond = respond
        endpoint = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):  # http.server's naming
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                step = body["messages"][0]["content"].splitlines()[0].removeprefix("Step: ")
                endpoint.requests.append({"path": self.path, "headers": dict(self.headers), "body": body, "step": step})
                n = sum(r["step"] == step for r in endpoint.requests)
                status, content, delay = endpoint.respond(step, body, n)
                time.sleep(delay)
                if status == 200:
                    payload = {"id": f"chatcmpl-{len(endpoint.requests)}", "object": "chat.completion", "created": 0,
                               "model": body["model"], "choices": [{"index": 0, "finish_reason": "stop",
                                                                    "message": {"role": "assistant", "content": content}}]}
                else:
                    payload = {"error": {"message": content, "type": "server_error"}}
                data = json.dumps(payload).encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up waiting: that was the point

            def log_message(self, *args):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
        self.thread.start()
        self.base_url = f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def steps(self) -> list[str]:
        return [r["step"] for r in self.requests]

    def close(self):
        self.server.shutdown()
        self.server.server_close()


def recorded(step, body, n):
    return 200, RECORDED["answers"][step], 0.0


@pytest.fixture
def endpoint_factory():
    made = []

    def make(respond=recorded):
        made.append(Endpoint(respond))
        return made[-1]

    yield make
    for e in made:
        e.close()


def _llm(endpoint, prompt=PROMPT, **kw):
    options = {"base_url": endpoint.base_url, "model": "test-model", "api_key": "sk-test", "timeout_s": 5.0,
               "retries": 2, "backoff_s": 0.01, **kw}
    return parse_prompt(prompt, backend="llm", **options)


def test_recorded_completions_give_the_spec_they_describe(endpoint_factory):
    endpoint = endpoint_factory()
    result = _llm(endpoint)
    assert result.backend == "llm" and result.warnings == []
    spec = result.spec
    assert spec.body.age_years == 35 and spec.body.phenotypes == {"gender": 1.0, "height": 0.8}
    assert (spec.hair.style, spec.hair.length) == ("curly", "shoulder")
    assert [(g.category, g.template) for g in spec.garments] == [("upper", "longsleeve"), ("lower", "skirt_pencil")]
    assert spec.garments[1].fit == {"length": "knee", "flare": "straight"}
    assert spec.body.prompt == "a tall woman in her thirties with curly red hair"
    assert endpoint.steps() == list(STEPS)


def test_requests_carry_headers_model_and_each_steps_schema(endpoint_factory):
    endpoint = endpoint_factory()
    _llm(endpoint)
    for request in endpoint.requests:
        assert request["path"] == "/v1/chat/completions"
        assert request["headers"]["Authorization"] == "Bearer sk-test"
        assert request["headers"]["Content-Type"] == "application/json"
        body = request["body"]
        assert body["model"] == "test-model" and body["temperature"] == 0.0
        assert body["response_format"]["type"] == "json_schema"
        assert [m["role"] for m in body["messages"]] == ["system", "user"]
    by_step = {r["step"]: r["body"] for r in endpoint.requests}
    body_schema = by_step["body"]["response_format"]["json_schema"]["schema"]
    assert set(body_schema["properties"]["phenotypes"]["properties"]) >= {"gender", "weight", "african"}
    assert body_schema["properties"]["phenotypes"]["properties"]["gender"] == {"type": "number", "minimum": 0.0, "maximum": 1.0}
    hair_schema = by_step["hair"]["response_format"]["json_schema"]["schema"]
    assert "beehive" not in hair_schema["properties"]["style"]["enum"]
    match_schema = by_step["matching"]["response_format"]["json_schema"]["schema"]
    assert set(match_schema["properties"]["templates"]["items"]["enum"]) >= {"tshirt", "jumpsuit", "skirt_circle"}
    # the body step's instructions list the parameters with their meanings
    assert "0 = male, 1 = female" in by_step["body"]["messages"][0]["content"]
    assert PROMPT in by_step["decompose"]["messages"][1]["content"]


def test_malformed_json_gets_one_repair_round_with_the_error(endpoint_factory):
    def respond(step, body, n):
        if step == "decompose" and n == 1:
            return 200, RECORDED["malformed"]["decompose"], 0.0
        return recorded(step, body, n)

    endpoint = endpoint_factory(respond)
    result = _llm(endpoint)
    assert result.backend == "llm"
    assert endpoint.steps() == ["decompose", "decompose", *STEPS[1:]]
    repair = endpoint.requests[1]["body"]["messages"]
    assert [m["role"] for m in repair] == ["system", "user", "assistant", "user"]
    assert repair[2]["content"] == RECORDED["malformed"]["decompose"]
    assert "not valid JSON" in repair[3]["content"]


def test_invalid_values_are_sent_back_and_repaired(endpoint_factory):
    def respond(step, body, n):
        if step in ("hair", "matching") and n == 1:
            return 200, RECORDED["malformed"][step], 0.0  # an unknown style; templates in the wrong category
        return recorded(step, body, n)

    endpoint = endpoint_factory(respond)
    result = _llm(endpoint)
    assert result.backend == "llm" and result.spec.hair.style == "curly"
    repairs = {r["step"]: r["body"]["messages"][-1]["content"] for r in endpoint.requests if len(r["body"]["messages"]) == 4}
    assert "'beehive'" in repairs["hair"] and "curly" in repairs["hair"]  # the error lists the valid styles
    assert "choose a template of category" in repairs["matching"]


def test_two_bad_answers_fall_back_to_rules_with_a_warning(endpoint_factory):
    def respond(step, body, n):
        return (200, RECORDED["malformed"]["hair"], 0.0) if step == "hair" else recorded(step, body, n)

    endpoint = endpoint_factory(respond)
    result = _llm(endpoint)
    assert result.backend == "rules"
    assert "llm backend failed" in result.warnings[0] and "hair" in result.warnings[0]
    assert result.spec == parse_prompt(PROMPT).spec
    assert endpoint.steps().count("hair") == 2  # one repair round, no more


def test_timeout_is_retried_with_backoff(endpoint_factory):
    def respond(step, body, n):
        delay = 2.0 if step == "decompose" and n == 1 else 0.0
        return 200, RECORDED["answers"][step], delay

    endpoint = endpoint_factory(respond)
    started = time.monotonic()
    result = _llm(endpoint, timeout_s=0.3, backoff_s=0.05)
    assert result.backend == "llm"
    assert endpoint.steps()[:2] == ["decompose", "decompose"]
    assert time.monotonic() - started < 5.0


def test_http_500_is_retried_then_falls_back_to_rules(endpoint_factory):
    endpoint = endpoint_factory(lambda step, body, n: (500, "overloaded", 0.0))
    started = time.monotonic()
    result = _llm(endpoint, retries=2, backoff_s=0.05)
    elapsed = time.monotonic() - started
    assert endpoint.steps() == ["decompose"] * 3  # the first try and two retries
    assert elapsed >= 0.05 + 0.1  # backoff doubled between retries
    assert result.backend == "rules" and "HTTP 500" in result.warnings[0]
    assert [g.template for g in result.spec.garments] == ["longsleeve", "skirt_pencil"]


def test_rejected_json_schema_steps_down_to_json_object(endpoint_factory):
    def respond(step, body, n):
        if body.get("response_format", {}).get("type") == "json_schema":
            return 400, "response_format json_schema is not supported", 0.0
        return recorded(step, body, n)

    endpoint = endpoint_factory(respond)
    result = _llm(endpoint)
    assert result.backend == "llm"
    formats = [r["body"].get("response_format", {}).get("type") for r in endpoint.requests]
    assert formats == ["json_schema", *["json_object"] * len(STEPS)]  # asked once, then remembered
    assert any("json_object" in w for w in result.warnings)


def test_unreachable_endpoint_falls_back(endpoint_factory):
    endpoint = endpoint_factory()
    url = endpoint.base_url
    endpoint.close()  # nothing listens there now
    result = parse_prompt("a man in a red t-shirt", backend="llm", base_url=url, model="m", retries=1, backoff_s=0.01)
    assert result.backend == "rules" and "cannot reach" in result.warnings[0]


def test_options_come_from_the_environment(monkeypatch, endpoint_factory):
    endpoint = endpoint_factory()
    monkeypatch.setenv("TAILOR_LLM_BASE_URL", endpoint.base_url)
    monkeypatch.setenv("TAILOR_LLM_MODEL", "env-model")
    monkeypatch.delenv("TAILOR_LLM_API_KEY", raising=False)
    monkeypatch.setenv("OPENAI_API_KEY", "sk-env")
    assert parse_prompt(PROMPT, backend="llm").backend == "llm"
    assert endpoint.requests[0]["headers"]["Authorization"] == "Bearer sk-env"
    assert endpoint.requests[0]["body"]["model"] == "env-model"


def test_cli_llm_backend_json(endpoint_factory, capsys):
    endpoint = endpoint_factory()
    code = main(["parse", PROMPT, "--backend", "llm", "--json", "--base-url", endpoint.base_url, "--model", "m"])
    assert code == 0
    spec = json.loads(capsys.readouterr().out)
    assert [g["template"] for g in spec["garments"]] == ["longsleeve", "skirt_pencil"]


def test_bad_options_are_named(monkeypatch):
    monkeypatch.delenv("TAILOR_LLM_BASE_URL", raising=False)
    monkeypatch.delenv("TAILOR_LLM_MODEL", raising=False)
    with pytest.raises(InvalidParameterError, match="--base-url"):
        llm_options(model="m")
    with pytest.raises(InvalidParameterError, match="--model"):
        llm_options(base_url="http://127.0.0.1:1/v1")
    with pytest.raises(InvalidParameterError, match="not an http"):
        llm_options(base_url="ftp://x", model="m")
    with pytest.raises(InvalidParameterError, match="unknown LLM option"):
        llm_options(base_url="http://127.0.0.1:1/v1", model="m", temprature=0.2)


def test_every_step_has_a_packaged_prompt():
    for step in (*STEPS, "repair"):
        assert prompt_template(step).strip()
    assert prompt_template("decompose").startswith("Step: decompose")


def test_non_retryable_http_errors_fail_at_once(endpoint_factory):
    endpoint = endpoint_factory(lambda step, body, n: (401, "bad key", 0.0))
    client = ChatClient(llm_options(base_url=endpoint.base_url, model="m", retries=3, backoff_s=0.01))
    with pytest.raises(LLMError, match="HTTP 401"):
        client.complete("decompose", [{"role": "system", "content": "Step: decompose"}], {})
    assert len(endpoint.requests) == 1
