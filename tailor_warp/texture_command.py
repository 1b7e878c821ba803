"""``tailor texture AVATAR [--garment ID] [--pattern NAME] [--colors C ...] [--backend procedural|diffusers]``.

Retextures an existing avatar: every garment (or the one ``--garment`` names) gets the fabric its
spec asks for (the avatar's ``report.json``; options override the pattern and colours), its maps
are written under ``garments/textures/`` (albedo PNG, normal and roughness PNG or EXR, ``.tx``
with ``--tx`` where ``maketx`` exists), its layer is rewritten with the maps wired and the fabric's
simulation parameters, the previews are re-rendered if the avatar has them, and the figures go
under ``texture`` in ``report.json``. Run ``tailor simcheck`` afterwards to drape the new fabric.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging

from tailor_warp.errors import unknown_name_error
from tailor_warp.spec import TEXTURE_KINDS

log = logging.getLogger(__name__)

BACKEND_CHOICES = ("procedural", "diffusers")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", help="an avatar folder or its avatar.usda")
    parser.add_argument("--garment", help="the garment's id (its layer's name); default: every garment")
    parser.add_argument("--pattern", choices=TEXTURE_KINDS, help="fabric pattern (default: what the garment's spec says)")
    parser.add_argument("--colors", nargs="+", metavar="COLOR", help="colour names or #rrggbb, the main colour first")
    parser.add_argument("--sett", help="tartan thread count for --pattern plaid, e.g. 'K4 R24 K24 Y4'")
    parser.add_argument("--backend", choices=BACKEND_CHOICES, default="procedural", help="texture generator")
    parser.add_argument("--texture-model", help="local SDXL + depth ControlNet folder for --backend diffusers")
    parser.add_argument("--decal", help="an image (PNG with alpha) to place on the garment")
    parser.add_argument("--decal-at", choices=("chest", "back"), default="chest", help="where the decal goes")
    parser.add_argument("--decal-width-cm", type=float, default=20.0, help="decal width on the garment (cm)")
    parser.add_argument("--size", type=int, help="texture side in texels (default: 10 texels per cm, within 5 %%)")
    parser.add_argument("--format", choices=("png", "exr"), default="png", help="file format of the normal and roughness maps")
    parser.add_argument("--tx", action="store_true", help="also write mip-mapped .tx files with maketx (where installed)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the avatar's, else 0)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")


def color_value(text: str) -> tuple[float, float, float]:
    """An sRGB colour from a colour word of the parser's lexicon or ``#rrggbb``."""
    from tailor_warp.cli import srgb_color
    from tailor_warp.parse.lexicon import COLORS

    return srgb_color(text, COLORS)


def run(args: argparse.Namespace) -> int:
    from tailor_warp.atomic import write_json_atomic
    from tailor_warp.body import read_body
    from tailor_warp.sim.fabrics import fabric_named
    from tailor_warp.texture.decal import apply_decal, read_decal
    from tailor_warp.texture.design import design_for, garment_spec_for
    from tailor_warp.texture.stage import texture_garments, write_textures
    from tailor_warp.usd.avatar import avatar_file
    from tailor_warp.usd.garment import GARMENT_DIR, garment_id, read_garments, write_garment_layer
    from tailor_warp.usd.stage import validation_errors

    avatar = avatar_file(args.avatar)
    body = read_body(avatar)
    garments = read_garments(avatar)
    report = avatar.parent / "report.json"
    summary = json.loads(report.read_text()) if report.is_file() else {}
    specs = garment_spec_for(garments, summary.get("spec"))
    seed = args.seed if args.seed is not None else int(summary.get("seed", 0))
    chosen = [i for i, g in enumerate(garments) if args.garment is None or garment_id(g.name) == args.garment]
    if not chosen:
        raise unknown_name_error("garment", args.garment, [garment_id(g.name) for g in garments])
    colors = [color_value(c) for c in args.colors] if args.colors else None
    designs = []
    for index in chosen:
        designs.append(design_for(specs[index], seed + index, args.pattern, colors, args.sett))
    results = texture_garments([specs[i] for i in chosen], [garments[i] for i in chosen], seed, args.backend,
                               args.texture_model, body, designs, args.device, args.size)
    textures_dir = avatar.parent / GARMENT_DIR / "textures"
    figures = dict(summary.get("texture") or {})
    for index, result in zip(chosen, results):
        garment = dataclasses.replace(garments[index], fabric=result.fabric)
        maps = result.maps()
        if args.decal:
            occluders = [(body.vertices, body.faces)]
            maps["albedo"], landed = apply_decal(maps["albedo"], garment, read_decal(args.decal), args.decal_at,
                                                 args.decal_width_cm, occluders, args.device)
            result.figures["decal_landed"] = round(landed, 4)
        write_textures(textures_dir, garment_id(garment.name), maps, args.format, args.tx)
        write_garment_layer(avatar, garment, fabric=fabric_named(result.fabric))
        garments[index] = garment
        figures[garment.name] = result.figures
        log.info("texture: %s %s (%s) %d^2 at %.1f texels/cm in %.1f s", garment.name, result.figures["pattern"],
                 result.fabric, result.figures["texels"], result.figures["texels_per_cm"], result.figures["seconds"])
    errors = validation_errors(avatar)
    if errors:  # our own writers broke the contract: a bug
        raise RuntimeError(f"{avatar} fails USD validation after retexturing: {errors}")
    previews = avatar.parent / "previews"
    if previews.is_dir():
        from tailor_warp.hair.preview import preview_strands
        from tailor_warp.preview import avatar_meshes, render_previews
        from tailor_warp.texture.stage import garment_albedos
        from tailor_warp.usd.hair import read_hair

        hair = read_hair(avatar)
        render_previews(avatar_meshes(body, garments, garment_textures=garment_albedos(textures_dir, garments)), previews,
                        device=args.device, strands=preview_strands(hair) if hair is not None else None)
    if summary:
        summary["texture"] = figures
        write_json_atomic(report, summary)
    return 0
