"""``tailor parse "prompt"``: print the AvatarSpec a prompt describes.

The spec goes to stdout (JSON with ``--json``, a readable summary otherwise); warnings go to
stderr, one per line, so ``tailor parse --json ... > spec.json`` keeps a clean file.
"""

from __future__ import annotations

import argparse
import json
import sys

from tailor_warp.parse import BACKENDS, MATCHERS, ParseResult, parse_prompt
from tailor_warp.parse.llm import ENV_BASE_URL, ENV_MODEL


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("prompt", help="the description of the avatar, in quotes")
    parser.add_argument("--backend", choices=BACKENDS, default="rules", help="rules (offline, default) or llm")
    parser.add_argument("--json", action="store_true", help="print the spec as JSON")
    parser.add_argument("--library", action="append", default=[], metavar="DIR",
                        help="a user template library folder with a manifest.json (repeatable)")
    parser.add_argument("--matcher", choices=MATCHERS, default="lexical",
                        help="template matching: lexical (BM25, default) or embed (needs the embed extra)")
    llm = parser.add_argument_group("llm backend (any OpenAI-compatible endpoint)")
    llm.add_argument("--base-url", help=f"endpoint base URL, e.g. http://127.0.0.1:8000/v1 (default: ${ENV_BASE_URL})")
    llm.add_argument("--model", help=f"model name (default: ${ENV_MODEL})")
    llm.add_argument("--api-key", help="API key (default: $TAILOR_LLM_API_KEY or $OPENAI_API_KEY)")
    llm.add_argument("--timeout", type=float, default=60.0, metavar="S", help="seconds per request (default 60)")
    llm.add_argument("--retries", type=int, default=2, help="retries after a failed request (default 2)")


def run(args: argparse.Namespace) -> int:
    options = {}
    if args.backend == "llm":
        options = {"base_url": args.base_url, "model": args.model, "api_key": args.api_key,
                   "timeout_s": args.timeout, "retries": args.retries}
    result = parse_prompt(args.prompt, args.backend, libraries=args.library, matcher=args.matcher, **options)
    for warning in result.warnings:
        print(f"tailor parse: warning: {warning}", file=sys.stderr)
    print(json.dumps(result.spec.to_dict(), indent=2) if args.json else summary(result))
    return 0


def summary(result: ParseResult) -> str:
    """A few readable lines: body, hair, then one line per garment."""
    spec = result.spec
    body = spec.body
    parts = [f"{k} {v:.2f}" for k, v in sorted(body.phenotypes.items())]
    if body.age_years is not None:
        parts.insert(0, f"age {body.age_years:g} years")
    if body.height_cm is not None:
        parts.insert(0, f"height {body.height_cm:g} cm")
    lines = [f"backend: {result.backend}", f"body:    {', '.join(parts) or 'Anny average'}"]
    hair = spec.hair
    lines.append(f"hair:    {hair.style}, {hair.length}, colour {_hex(hair.color_rgb)}, facial hair {hair.facial_hair}")
    for g in spec.garments:
        colours = " ".join(_hex(c) for c in g.colors_rgb) or "unspecified colour"
        fit = ", ".join(f"{k} {v}" for k, v in g.fit.items())
        asymmetric = [part for part, ok in (("geometry", g.symmetric_geometry), ("texture", g.symmetric_texture)) if not ok]
        symmetry = f", asymmetric {' and '.join(asymmetric)}" if asymmetric else ""
        lines.append(f"{g.category + ':':8} {g.template} ({g.description}): {colours}, {g.pattern}, {g.material}"
                     f"{', ' + fit if fit else ''}{symmetry}")
    return "\n".join(lines)


def _hex(rgb: tuple[float, float, float]) -> str:
    return "#" + "".join(f"{round(c * 255):02x}" for c in rgb)
