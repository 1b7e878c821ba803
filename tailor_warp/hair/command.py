"""``tailor hair AVATAR [--style S] [--length L] [--color NAME|#hex] [--facial-hair F] [--density D]``.

(Re)grooms an existing avatar: reads its body and garments, keeps the hair it has (or the spec's
defaults) for every option not given, grows the groom clear of body and garments, writes
``hair.usdc`` (replacing any earlier one) into the avatar's sublayers, re-renders the previews if
the avatar has them, and records the groom's figures under ``hair`` in ``report.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
from pathlib import Path

from tailor_warp.spec import FACIAL_HAIR, HAIR_LENGTHS, HAIR_STYLES

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", help="an avatar folder or its avatar.usda")
    parser.add_argument("--style", choices=HAIR_STYLES, help="hairstyle (default: the avatar's, else 'short')")
    parser.add_argument("--length", choices=HAIR_LENGTHS, help="hair length word")
    parser.add_argument("--color", help="a colour name (brown, blonde, red, ...) or #rrggbb")
    parser.add_argument("--facial-hair", choices=FACIAL_HAIR, help="facial hair")
    parser.add_argument("--density", choices=("preview", "render"), default="preview",
                        help="strand count: preview (20k scalp strands) or render (100k)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the avatar's, else 0)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")


def hair_color(text: str) -> tuple[float, float, float]:
    """An sRGB colour from a hair colour word of the parser's lexicon or ``#rrggbb``."""
    from tailor_warp.cli import srgb_color
    from tailor_warp.parse.lexicon import HAIR_COLOR_WORDS

    return srgb_color(text, HAIR_COLOR_WORDS, "hair colour")


def run(args: argparse.Namespace) -> int:
    from tailor_warp.atomic import write_json_atomic
    from tailor_warp.body import read_body
    from tailor_warp.hair import grow_hair, write_hair_layer
    from tailor_warp.hair.preview import preview_strands
    from tailor_warp.spec import HairSpec
    from tailor_warp.usd.avatar import avatar_file
    from tailor_warp.usd.garment import read_garments
    from tailor_warp.usd.hair import read_hair
    from tailor_warp.usd.stage import validation_errors

    avatar = avatar_file(args.avatar)
    body = read_body(avatar)
    garments = read_garments(avatar)
    earlier = read_hair(avatar)
    spec = earlier.spec if earlier is not None else HairSpec()
    changes = {"style": args.style, "length": args.length, "facial_hair": args.facial_hair,
               "color_rgb": hair_color(args.color) if args.color else None}
    spec = dataclasses.replace(spec, **{k: v for k, v in changes.items() if v is not None})
    seed = args.seed if args.seed is not None else (earlier.seed if earlier is not None else 0)
    hair = grow_hair(spec, body, garments, density=args.density, seed=seed, device=args.device)
    layer = write_hair_layer(avatar, hair, body, device=args.device)
    errors = validation_errors(avatar)
    if errors:  # our own writer broke the contract: a bug
        raise RuntimeError(f"{avatar} fails USD validation after writing {layer}: {errors}")
    previews = avatar.parent / "previews"
    if previews.is_dir():  # drawn as 'tailor preview' draws them: with the avatar's own albedo maps
        from tailor_warp.preview import render_previews
        from tailor_warp.preview_command import stored_meshes
        from tailor_warp.usd.stage import open_stage

        render_previews(stored_meshes(open_stage(avatar), body, garments), previews, device=args.device,
                        strands=preview_strands(hair))
    report = avatar.parent / "report.json"
    if report.is_file():
        summary = json.loads(report.read_text())
        summary["hair"] = hair.figures()
        write_json_atomic(report, summary)
    figures = hair.figures()
    log.info("hair: %s (%s, %s) %d strands, %d points in %.1f s -> %s", figures["style"], spec.length, spec.facial_hair,
             figures["strands"], figures["points"], figures["seconds"], Path(layer))
    return 0
