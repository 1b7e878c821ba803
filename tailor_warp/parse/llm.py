"""The LLM parser: Tailor's in-context steps against any OpenAI-compatible chat endpoint.

Five steps, each one chat completion with its instruction prompt (``prompts/*.txt``) and a JSON
schema cut from ``avatar_spec_json_schema()``: decomposition into body and garment phrases, body
parameters (Anny's names, ranges and meanings), hair, garment categorization, template matching.
Each answer is validated; a bad one gets one repair round with the error sent back. Transport
failures (timeouts, HTTP 5xx, 429) are retried with exponential backoff. The client is the
standard library's ``urllib``, so no SDK is needed. ``parse_llm`` falls back to the rules parser
(with a warning) when the endpoint cannot produce a valid spec.
"""

from __future__ import annotations

import json
import logging
import os
import string
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from tailor_warp import __version__
from tailor_warp.errors import InvalidParameterError, TailorError
from tailor_warp.parse.matching import Template, template_library
from tailor_warp.parse.result import ParseResult
from tailor_warp.parse.rules import complete_outfit, parse_rules
from tailor_warp.spec import (
    FACIAL_HAIR,
    FIT_NUMBERS_CM,
    FIT_WORDS,
    HAIR_LENGTHS,
    HAIR_STYLES,
    MATERIALS,
    PATTERNS,
    AvatarSpec,
    avatar_spec_json_schema,
)

log = logging.getLogger(__name__)

# What each phenotype means, for the body step (Anny's conventions; 0.5 is the model's average).
PHENOTYPE_DESCRIPTIONS: dict[str, str] = {
    "gender": "0 = male, 1 = female, 0.5 = androgynous",
    "muscle": "0 = very little muscle, 0.5 = average, 1 = very muscular (bodybuilder)",
    "weight": "0 = very thin, 0.5 = average, 1 = very heavy (obese)",
    "height": "0 = very short for the age, 0.5 = average, 1 = very tall",
    "proportions": "0 = unusual body proportions, 1 = idealised proportions",
    "cupsize": "0 = small breasts, 1 = large breasts (mostly for women)",
    "firmness": "0 = soft, 1 = firm breast tissue",
    "african": "weight of the African ethnicity blend",
    "asian": "weight of the (East) Asian ethnicity blend",
    "caucasian": "weight of the Caucasian (European) ethnicity blend",
}
ENV_BASE_URL, ENV_MODEL, ENV_API_KEYS = "TAILOR_LLM_BASE_URL", "TAILOR_LLM_MODEL", ("TAILOR_LLM_API_KEY", "OPENAI_API_KEY")
# Constrained output, most to least strict; a server that rejects one gets the next.
RESPONSE_FORMATS: tuple[str, ...] = ("json_schema", "json_object", "plain")


class LLMError(Exception):
    """The endpoint could not produce a usable answer (after retries and the repair round)."""


@dataclass
class LLMOptions:
    """Where and how to ask: the endpoint (``.../v1``), model, key, and the patience of the client."""

    base_url: str
    model: str
    api_key: str | None = None
    timeout_s: float = 60.0
    retries: int = 2
    backoff_s: float = 1.0
    temperature: float = 0.0


def llm_options(
    base_url: str | None = None,
    model: str | None = None,
    api_key: str | None = None,
    **settings: Any,
) -> LLMOptions:
    """Options from the arguments, falling back to TAILOR_LLM_BASE_URL, TAILOR_LLM_MODEL and
    TAILOR_LLM_API_KEY (or OPENAI_API_KEY)."""
    base_url = base_url or os.environ.get(ENV_BASE_URL)
    model = model or os.environ.get(ENV_MODEL)
    if not base_url:
        raise InvalidParameterError(
            f"the llm backend has no endpoint: pass --base-url (e.g. http://127.0.0.1:8000/v1) or set {ENV_BASE_URL}"
        )
    if not base_url.startswith(("http://", "https://")):
        raise InvalidParameterError(f"LLM base URL {base_url!r} is not an http(s) URL: expected e.g. http://127.0.0.1:8000/v1")
    if not model:
        raise InvalidParameterError(f"the llm backend has no model name: pass --model or set {ENV_MODEL}")
    api_key = api_key or next((os.environ[k] for k in ENV_API_KEYS if os.environ.get(k)), None)
    unknown = set(settings) - {"timeout_s", "retries", "backoff_s", "temperature"}
    if unknown:
        raise InvalidParameterError(f"unknown LLM option(s) {sorted(unknown)}: expected timeout_s, retries, backoff_s, temperature")
    options = LLMOptions(base_url.rstrip("/"), model, api_key, **settings)
    if options.timeout_s <= 0 or options.retries < 0 or options.backoff_s < 0:
        raise InvalidParameterError("LLM timeout_s must be > 0, retries and backoff_s >= 0")
    return options


def parse_llm(
    prompt: str,
    libraries: Sequence[str | Path] = (),
    matcher: str = "lexical",
    **options: Any,
) -> ParseResult:
    """The AvatarSpec an LLM endpoint reads in ``prompt``; the rules parser's, with a warning, when it fails."""
    if not prompt or not prompt.strip():
        raise InvalidParameterError("prompt is empty: expected a description such as 'a tall woman in a red dress'")
    opts = llm_options(**options)
    templates = template_library(libraries)
    client = ChatClient(opts)
    try:
        spec = _ask_steps(client, prompt.strip(), templates)
    except LLMError as exc:
        fallback = parse_rules(prompt, libraries, matcher)
        fallback.warnings.insert(0, f"the llm backend failed ({exc}): used the offline rules parser instead")
        return fallback
    spec.garments = complete_outfit(spec.garments, templates, matcher, client.warnings)
    return ParseResult(spec, client.warnings, "llm")


def _ask_steps(client: ChatClient, prompt: str, templates: list[Template]) -> AvatarSpec:
    parts = client.ask("decompose", _prompt("decompose"), f"Description: {prompt}", _decomposition_schema(), _check_decomposition)
    body = client.ask("body", _prompt("body", parameters=_parameter_table()), f"Body: {parts['body']}",
                      _body_schema(), _check_body)
    hair = client.ask("hair", _prompt("hair", styles=_names(HAIR_STYLES), lengths=_names(HAIR_LENGTHS),
                                      facial_hair=_names(FACIAL_HAIR)),
                      f"Body: {parts['body']}", _schema_of("hair"), _check_hair)
    spec: dict[str, Any] = {"prompt": prompt, "body": {**body, "prompt": parts["body"]},
                            "hair": {**hair, "prompt": parts["body"]}, "garments": []}
    if parts["garments"]:  # none named: complete_outfit dresses the default, with a warning
        garments = client.ask("garments", _prompt("garments", patterns=_names(PATTERNS), materials=_names(MATERIALS),
                                                  fit=_fit_table()),
                              f"Garments: {json.dumps(parts['garments'])}", _garments_schema(), _check_garments)["garments"]
        listing = "\n".join(f"- {t.name}, {t.category}: {t.description}" for t in templates)
        chosen = client.ask(
            "matching", _prompt("matching", templates=listing),
            "Garments: " + json.dumps([{"category": g["category"], "description": g["description"]} for g in garments]),
            _matching_schema(templates, len(garments)), _matching_check(templates, garments),
        )["templates"]
        symmetric = {t.name: t.symmetric for t in templates}
        spec["garments"] = [
            {**g, "template": name, "symmetric_geometry": bool(g.get("symmetric_geometry", True)) and symmetric[name]}
            for g, name in zip(garments, chosen)
        ]
    try:
        return AvatarSpec.from_dict(spec)
    except TailorError as exc:  # every step validated; the assembled spec should too
        raise LLMError(f"the assembled spec is invalid: {exc}") from None


class ChatClient:
    """One endpoint's chat completions: constrained output, retries, and the repair round."""

    def __init__(self, options: LLMOptions) -> None:
        self.options = options
        self.format = RESPONSE_FORMATS[0]
        self.warnings: list[str] = []

    def ask(self, step: str, system: str, user: str, schema: dict[str, Any], check: Callable[[Any], Any]) -> Any:
        """The checked JSON answer of one step; a bad answer gets one repair round, then ``LLMError``."""
        messages = [{"role": "system", "content": system}, {"role": "user", "content": user}]
        for attempt in range(2):
            content = self.complete(step, messages, schema)
            try:
                answer = _json_answer(content)
                check(answer)
                return answer
            except (TailorError, ValueError, KeyError, TypeError) as exc:
                error = str(exc)
            if attempt == 0:
                log.info("llm step %s: repairing (%s)", step, error)
                messages += [{"role": "assistant", "content": content},
                             {"role": "user", "content": _prompt("repair", error=error)}]
        raise LLMError(f"step {step!r} answered invalid output twice: {error}")

    def complete(self, step: str, messages: list[dict[str, str]], schema: dict[str, Any]) -> str:
        """The content of one completion, retrying transport failures and stepping down the format."""
        while True:
            body = {"model": self.options.model, "messages": messages, "temperature": self.options.temperature}
            if self.format == "json_schema":
                body["response_format"] = {"type": "json_schema", "json_schema": {"name": f"tailor_{step}", "schema": schema}}
            elif self.format == "json_object":
                body["response_format"] = {"type": "json_object"}
            try:
                reply = self._post(body)
            except _FormatRejected as exc:
                if self.format == RESPONSE_FORMATS[-1]:
                    raise LLMError(f"the endpoint rejected the request: {exc}") from None
                nxt = RESPONSE_FORMATS[RESPONSE_FORMATS.index(self.format) + 1]
                self.warnings.append(f"the endpoint rejected response_format {self.format} ({exc}): using {nxt}")
                self.format = nxt
                continue
            try:
                return str(reply["choices"][0]["message"]["content"])
            except (KeyError, IndexError, TypeError):
                raise LLMError(f"the endpoint's reply has no choices[0].message.content: {str(reply)[:200]}") from None

    def _post(self, body: dict[str, Any]) -> dict[str, Any]:
        opts = self.options
        headers = {"Content-Type": "application/json", "Accept": "application/json",
                   "User-Agent": f"tailor-warp/{__version__}"}
        if opts.api_key:
            headers["Authorization"] = f"Bearer {opts.api_key}"
        data = json.dumps(body).encode("utf-8")
        url = f"{opts.base_url}/chat/completions"
        failure = ""
        for attempt in range(opts.retries + 1):
            if attempt:
                time.sleep(opts.backoff_s * 2 ** (attempt - 1))
            request = urllib.request.Request(url, data=data, headers=headers, method="POST")
            try:
                with urllib.request.urlopen(request, timeout=opts.timeout_s) as response:
                    return json.loads(response.read().decode("utf-8"))
            except urllib.error.HTTPError as exc:
                detail = exc.read().decode("utf-8", "replace")[:300]
                if exc.code in (400, 422) and "response_format" in body:
                    raise _FormatRejected(f"HTTP {exc.code}: {detail}") from None
                if exc.code != 429 and exc.code < 500:
                    raise LLMError(f"{url} answered HTTP {exc.code}: {detail}") from None
                failure = f"HTTP {exc.code}"
            except TimeoutError:
                failure = f"no answer within {opts.timeout_s:g} s"
            except urllib.error.URLError as exc:
                failure = f"timed out after {opts.timeout_s:g} s" if isinstance(exc.reason, TimeoutError) else f"cannot reach {url}: {exc.reason}"
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                failure = f"the reply is not JSON ({exc})"
            except (ConnectionError, OSError) as exc:
                failure = f"connection failed: {exc}"
            log.info("llm request failed (%s), attempt %d of %d", failure, attempt + 1, opts.retries + 1)
        raise LLMError(f"{url}: {failure} ({opts.retries + 1} attempts)")


class _FormatRejected(Exception):
    """HTTP 400/422 on a request with response_format: the server may not support that format."""


# --- prompts and schemas ----------------------------------------------------------------------


def prompt_template(name: str) -> str:
    """The text of one packaged instruction prompt (``prompts/<name>.txt``)."""
    return resources.files("tailor_warp.parse").joinpath("prompts", f"{name}.txt").read_text(encoding="utf-8")


def _prompt(name: str, **values: str) -> str:
    return string.Template(prompt_template(name)).substitute(values)


def _names(words: Sequence[str]) -> str:
    return ", ".join(f'"{w}"' for w in words)


def _parameter_table() -> str:
    return "\n".join(f'- "{name}" in [0, 1]: {text}' for name, text in PHENOTYPE_DESCRIPTIONS.items())


def _fit_table() -> str:
    lines = [f'  - "{key}": one of {_names(words)}' for key, words in FIT_WORDS.items()]
    lines += [f'  - "{key}": a number in [{lo:g}, {hi:g}]' for key, (lo, hi) in FIT_NUMBERS_CM.items()]
    return "\n".join(lines)


def _schema_of(part: str) -> dict[str, Any]:
    schema = json.loads(json.dumps(avatar_spec_json_schema()["properties"][part]))
    schema["properties"].pop("prompt", None)
    return schema


def _decomposition_schema() -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False, "required": ["body", "garments"],
            "properties": {"body": {"type": "string"}, "garments": {"type": "array", "items": {"type": "string"}}}}


def _body_schema() -> dict[str, Any]:
    schema = _schema_of("body")
    schema["properties"].pop("local_changes")
    schema["properties"]["phenotypes"]["properties"].pop("age")
    return schema


def _garments_schema() -> dict[str, Any]:
    item = json.loads(json.dumps(avatar_spec_json_schema()["properties"]["garments"]["items"]))
    item["properties"].pop("template")
    item["required"] = ["category", "description"]
    return {"type": "object", "additionalProperties": False, "required": ["garments"],
            "properties": {"garments": {"type": "array", "items": item, "minItems": 1, "maxItems": 2}}}


def _matching_schema(templates: list[Template], count: int) -> dict[str, Any]:
    return {"type": "object", "additionalProperties": False, "required": ["templates"],
            "properties": {"templates": {"type": "array", "items": {"enum": [t.name for t in templates]},
                                         "minItems": count, "maxItems": count}}}


def _json_answer(content: str) -> Any:
    text = content.strip()
    if text.startswith("```"):  # a fenced block, as chat models like to answer
        text = text.split("\n", 1)[1] if "\n" in text else text[3:]
        text = text.rsplit("```", 1)[0]
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"the answer is not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None


def _check_object(answer: Any, keys: set[str], step: str) -> None:
    if not isinstance(answer, dict):
        raise TypeError(f"the {step} answer must be a JSON object, got {type(answer).__name__}")
    missing = keys - set(answer)
    if missing:
        raise ValueError(f"the {step} answer lacks {sorted(missing)}")


def _check_decomposition(answer: Any) -> None:
    _check_object(answer, {"body", "garments"}, "decompose")
    if not isinstance(answer["body"], str) or not isinstance(answer["garments"], list) or not all(
            isinstance(g, str) for g in answer["garments"]):
        raise ValueError('expected {"body": string, "garments": [string, ...]}')


def _check_body(answer: Any) -> None:
    _check_object(answer, set(), "body")
    fields = {k: v for k, v in answer.items() if k in ("phenotypes", "age_years", "height_cm")}
    extra = set(answer) - set(fields)
    if extra:
        raise ValueError(f"unexpected keys {sorted(extra)}: expected phenotypes, age_years, height_cm")
    AvatarSpec.from_dict({"body": fields})


def _check_hair(answer: Any) -> None:
    _check_object(answer, set(), "hair")
    AvatarSpec.from_dict({"hair": answer})


def _check_garments(answer: Any) -> None:
    _check_object(answer, {"garments"}, "garments")
    items = answer["garments"]
    if not isinstance(items, list) or not items:
        raise ValueError("expected at least one garment in a list")
    AvatarSpec.from_dict({"garments": [{**g, "template": "any"} if isinstance(g, dict) else g for g in items]})
    if not all(isinstance(g.get("description"), str) for g in items):
        raise ValueError("every garment needs a description string")


def _matching_check(templates: list[Template], garments: list[dict[str, Any]]) -> Callable[[Any], None]:
    by_name = {t.name: t for t in templates}

    def check(answer: Any) -> None:
        _check_object(answer, {"templates"}, "matching")
        names = answer["templates"]
        if not isinstance(names, list) or len(names) != len(garments):
            raise ValueError(f"expected a list of {len(garments)} template names, one per garment")
        for name, garment in zip(names, garments):
            if name not in by_name:
                raise ValueError(f"unknown template {name!r}: expected one of {', '.join(by_name)}")
            if by_name[name].category != garment["category"]:
                raise ValueError(
                    f"template {name!r} is {by_name[name].category}, but the garment "
                    f"'{garment['description']}' is {garment['category']}: choose a template of category {garment['category']!r}"
                )

    return check
