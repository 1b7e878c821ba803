"""``tailor pattern export AVATAR --garment ID -o FILE``: a garment's sewing pattern as SVG and JSON.

``FILE`` ending in ``.svg`` gets the drawing and a ``.json`` of the same name beside it gets the
GarmentCode-style specification; ending in ``.json``, the other way round
(:mod:`tailor_warp.garments.pattern_export`). The pattern is the one the garment layer stores
(``primvars:tailor:pattern``): after ``generate`` or ``tailor fit``, the pattern re-flattened from
the fitted garment, which sews the delivered shape.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

log = logging.getLogger(__name__)

SUFFIXES = (".svg", ".json")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", choices=("export",), help="export: write the sewing pattern files")
    parser.add_argument("avatar", help="avatar.usda (or one garment layer) holding the garment")
    parser.add_argument("--garment", required=True, metavar="ID", help="the garment's name in the avatar")
    parser.add_argument("-o", "--out", required=True, metavar="FILE", help="FILE.svg or FILE.json; the other is written beside it")


def run(args: argparse.Namespace) -> int:
    from tailor_warp.atomic import ensure_writable_dir, write_text_atomic
    from tailor_warp.errors import InputFileError, InvalidParameterError
    from tailor_warp.garments.pattern_export import pattern_json_text, pattern_svg
    from tailor_warp.usd.garment import read_garments

    out = Path(args.out)
    if out.suffix.lower() not in SUFFIXES:
        raise InvalidParameterError(f"output {str(out)!r} has suffix {out.suffix!r}: expected .svg or .json")
    garments = {g.name: g for g in read_garments(args.avatar)}
    if args.garment not in garments:
        raise InvalidParameterError(f"avatar {args.avatar!r} has no garment {args.garment!r}: garments are {sorted(garments)}")
    garment = garments[args.garment]
    if garment.pattern_uv is None:
        raise InputFileError(f"garment {args.garment!r} in {args.avatar!r} carries no sewing pattern (primvars:tailor:pattern): "
                             "an imported mesh, or a layer written before patterns were stored; rebuild it with 'tailor fit'")
    ensure_writable_dir(out.parent)
    svg, spec = out.with_suffix(".svg"), out.with_suffix(".json")
    write_text_atomic(svg, pattern_svg(garment))
    write_text_atomic(spec, pattern_json_text(garment))
    log.info("wrote %s and %s (%d panels)", svg, spec, len(garment.panels))
    return 0
