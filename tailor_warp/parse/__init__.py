"""Prompt to AvatarSpec (Tailor §3.2): the offline ``rules`` parser, or an LLM endpoint.

``parse_prompt`` is the stage's entry point; ``tailor parse`` is its command.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tailor_warp.errors import unknown_name_error
from tailor_warp.parse.llm import parse_llm
from tailor_warp.parse.matching import MATCHERS, Match, Template, match_template, template_library
from tailor_warp.parse.result import BACKENDS, ParseResult
from tailor_warp.parse.rules import parse_rules

__all__ = [
    "BACKENDS", "MATCHERS", "Match", "ParseResult", "Template", "match_template", "parse_prompt", "template_library",
]


def parse_prompt(
    prompt: str,
    backend: str = "rules",
    *,
    libraries: Sequence[str | Path] = (),
    matcher: str = "lexical",
    **llm_options: Any,
) -> ParseResult:
    """The AvatarSpec described by ``prompt``, with the warnings a user should read.

    ``backend`` is "rules" (offline, deterministic, the default) or "llm" (an OpenAI-compatible
    endpoint: ``base_url``, ``model``, ``api_key``, ``timeout_s``, ``retries``, ``backoff_s``, or the
    TAILOR_LLM_* environment variables; it falls back to "rules" with a warning when the endpoint
    fails). ``libraries`` adds user template folders (each with a manifest.json) to the built-in
    templates; ``matcher`` is "lexical" (BM25) or "embed" (sentence embeddings, the ``embed`` extra).
    """
    if backend == "rules":
        if llm_options:
            raise unknown_name_error("rules backend option", min(llm_options), ["libraries", "matcher"])
        return parse_rules(prompt, libraries, matcher)
    if backend == "llm":
        return parse_llm(prompt, libraries, matcher, **llm_options)
    raise unknown_name_error("parse backend", backend, BACKENDS)
