"""``tailor package AVATAR -o avatar.usdz``: the avatar as one validating usdz archive.

Everything the avatar names (the root, body, garment and hair layers, the drape its variants
reference, the textures) goes into the package (:mod:`tailor_warp.usd.package`); exit 3 when
USD's validators report an error on the package, 2 for a missing avatar or a bad output path.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", help="an avatar folder or its avatar.usda")
    parser.add_argument("-o", "--out", default=None, help="the .usdz to write (default: avatar.usdz beside avatar.usda)")


def run(args: argparse.Namespace) -> int:
    from tailor_warp.usd.avatar import avatar_file
    from tailor_warp.usd.package import write_usdz

    avatar = avatar_file(args.avatar)
    out = write_usdz(avatar, Path(args.out) if args.out else avatar.with_suffix(".usdz"))
    log.info("package: %s (%.1f MB), USD validation clean", out, out.stat().st_size / 1e6)
    return 0
