"""``tailor body``: build a body from phenotypes and human inputs and write it as a USD avatar.

    tailor body --param gender=0.2 --param weight=0.6 --age 35 --height-cm 172 -o out/avatar.usda

With no parameters the body is an average adult (see ``tailor_warp.body.human``).
"""

from __future__ import annotations

import argparse
import logging

from tailor_warp.cli import assignment
from tailor_warp.errors import InvalidParameterError

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--param", action="append", default=[], type=assignment, metavar="NAME=VALUE",
                        help="Anny phenotype in [0, 1]: gender (0 male, 1 female), age, muscle, weight, height, "
                             "proportions, cupsize, firmness, african, asian, caucasian")
    parser.add_argument("--local", action="append", default=[], type=assignment, metavar="NAME=VALUE",
                        help="Anny local change in [-1, 1], e.g. 'breast-volume-vert-up=0.3'")
    parser.add_argument("--age", type=float, metavar="YEARS", help="age in years (overrides --param age)")
    parser.add_argument("--height-cm", type=float, metavar="CM", help="standing height in cm (overrides --param height)")
    parser.add_argument("-o", "--out", "--output", dest="out", required=True, metavar="PATH",
                        help="avatar.usda to write (or a folder); body.usdc and textures/ go beside it "
                             "(--output is the old spelling, deprecated)")
    parser.add_argument("--usda", action="store_true",
                        help="write the layers as text (.usda) instead of crate (.usdc); later commands keep the format")


def _numbers(kind: str, assignments: list[tuple[str, str]]) -> dict[str, float]:
    values = {}
    for name, text in assignments:
        try:
            values[name] = float(text)
        except ValueError:
            raise InvalidParameterError(f"{kind} {name}={text!r} is not a number") from None
    return values


def run(args: argparse.Namespace) -> int:
    from tailor_warp.atomic import ensure_writable_dir
    from tailor_warp.body import build_body, write_avatar
    from tailor_warp.spec import BodySpec
    from tailor_warp.usd.avatar import avatar_file

    ensure_writable_dir(avatar_file(args.out).parent)  # fail on a bad output before the model loads
    spec = BodySpec(
        phenotypes=_numbers("body parameter", args.param),
        local_changes=_numbers("local change", args.local),
        age_years=args.age,
        height_cm=args.height_cm,
    )
    body = build_body(spec)
    path = write_avatar(args.out, body, "usda" if args.usda else "usdc")
    m = body.measurements
    log.info(
        "wrote %s: height %.1f cm, bust %.1f, waist %.1f, hips %.1f cm",
        path, 100 * m["height"], 100 * m["bust_circumference"], 100 * m["waist_circumference"], 100 * m["hip_circumference"],
    )
    return 0
