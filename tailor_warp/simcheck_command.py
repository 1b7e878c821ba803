"""``tailor simcheck out/avatar.usda [--json] [--frames N] [--all-frames] [--fabric denim] [--pose arms-down|walk]``.

Exit codes: 0 READY, 3 NOT READY (every failed check is printed with its value and limit),
2 bad input.
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("avatar", help="avatar.usda with a body and at least one garment layer")
    parser.add_argument("--json", action="store_true", help="print the report as JSON instead of a table")
    parser.add_argument("--frames", type=int, default=None, help="most frames to simulate at 60 fps (default 120: 2 s); the drape ends earlier once settled")
    parser.add_argument("--all-frames", action="store_true", help="simulate every frame even after the garments have settled")
    parser.add_argument("--substeps", type=int, default=None, help="solver substeps per frame (default 2)")
    parser.add_argument("--iterations", type=int, default=None, help="solver iterations per substep (default 4)")
    parser.add_argument("--fabric", default=None, help="drape every garment in this fabric preset instead of its own")
    parser.add_argument("--arms-down", action="store_true", help="lower the arms from the A-pose during the drape")
    parser.add_argument("--pose", default=None, metavar="NAME",
                        help="move the body from rest into a test pose (arms-down, arms-forward, knee-bend, walk) over the first "
                             "40 frames and check the garments in it, draped and skinned by their own weights")
    parser.add_argument("--no-write", action="store_true", help="do not write drape.usdc and the report.json entry")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA when available)")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from tailor_warp.sim.drape import DrapeSettings
    from tailor_warp.sim.simcheck import simcheck_avatar

    chosen = {k: getattr(args, k) for k in ("frames", "substeps", "iterations") if getattr(args, k) is not None}
    settings = replace(DrapeSettings(), arms_down=args.arms_down, stop_when_settled=not args.all_frames, **chosen)
    result = simcheck_avatar(args.avatar, fabric=args.fabric, settings=settings, device=args.device,
                             progress=not args.json, write=not args.no_write, pose=args.pose)
    if args.json:
        print(json.dumps(result.report.to_dict(), indent=2))
    else:
        result.report.render()
    return 0 if result.report.ready else 3
