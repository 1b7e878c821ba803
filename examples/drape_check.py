"""Simulation readiness of one garment, the way a simulation TD checks an asset.

Builds a body and a template garment on it, settles it (its pattern flattened again from the
built shape, then a drape under gravity until it rests: what ``generate`` delivers), writes them
as an avatar, then runs simcheck on the USD files alone (as on any avatar this project wrote): a
Newton cloth drape on the garment's pattern with the fabric you name, then the READY / NOT READY
table with each check's value and limit, and ``drape.usdc`` (time-sampled points, a strain
primvar) sublayered strongest so a USD viewer plays the drape. Success looks like: ``READY``, the
drape settling within the 2 s and moving the settled garment by millimetres (``drift_mean``).

Run:

    python examples/drape_check.py out/drape [--template skirt_circle] [--fabric silk]
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> None:
    from tailor_warp.body import build_body, write_avatar
    from tailor_warp.garments import build_garment
    from tailor_warp.sim import simcheck_avatar
    from tailor_warp.sim.settle import settle
    from tailor_warp.usd.garment import write_garment_layer

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--template", default="skirt_circle")
    parser.add_argument("--fabric", default=None, help="a fabric preset (default: the template's own)")
    args = parser.parse_args()

    body = build_body()
    avatar = write_avatar(args.out, body)
    [garment], _ = settle(body, [build_garment(args.template, body)])
    write_garment_layer(avatar, garment)
    result = simcheck_avatar(avatar, fabric=args.fabric)
    result.report.render()
    print(f"drape layer: {args.out / 'drape.usdc'}")


if __name__ == "__main__":
    main()
