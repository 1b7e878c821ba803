"""What L_coll and L_blk prevent: the same fits with each loss switched off (Tailor's Table 2 idea).

Each case asks for something the two losses must hold back:

- ``longsleeve`` sleeves 12 cm longer: the cuffs would slide over the hands (wrist cylinders).
- ``skirt_pencil`` to the floor: with the translation pinned as in the paper (the Poisson solve
  keeps the centroid), lengthening the hem pushes the waistband up the torso, into the waist
  cylinder; the ``pinned`` variants show it. With the free translation (our default) the skirt
  moves down instead.
- ``trousers`` with the hem on the floor: the legs would cover the feet (ankle cylinders).
- ``tshirt`` skin-tight: ease pulls the fabric onto the skin, L_coll keeps it outside.

For every case and variant it prints the share of samples more than 2 mm inside the body, the
deepest penetration, the share of samples inside a blocking cylinder, and each target's error.
Success looks like: with all losses, penetration at most 0.1 % and no blocked samples; without
L_coll the penetration share rises; without L_blk the blocked share rises.

Run (about 2 minutes a fit on a laptop CPU at the defaults below):

    python examples/fit_ablation.py [--iterations 600] [--samples N] [--json out.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json

CASES = [
    ("longsleeve", {"sleeve_delta_cm": 12.0}),
    ("skirt_pencil", {"length": "floor"}),
    ("trousers", {"hem_above_floor_cm": 0.0}),
    ("tshirt", {"ease": "skin-tight"}),
]
VARIANTS = {"all losses": {}, "no L_coll": {"lambda_coll": 0.0}, "no L_blk": {"lambda_blk": 0.0}}
# the paper's setting, translation pinned by the centroid: where L_blk holds the skirt's waist
PINNED = {"pinned": {"free_translation": False}, "pinned no L_blk": {"free_translation": False, "lambda_blk": 0.0}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=600)
    parser.add_argument("--samples", type=int, help="default: the fit's own (5000 on the CPU, 50000 on CUDA)")
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args()

    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.garments import build_garment
    from tailor_warp.spec import GarmentSpec

    body = build_body()
    rows = []
    print(f"{'template':<13} {'variant':<15} {'pen >2mm %':>10} {'max mm':>7} {'blocked %':>9}  targets (error cm)")
    for template, fit in CASES:
        garment = build_garment(template, body)
        spec = GarmentSpec(category=garment.category, template=template, fit=fit)
        variants = VARIANTS | (PINNED if template == "skirt_pencil" else {})
        for variant, change in variants.items():
            settings = dataclasses.replace(FitSettings(iterations=args.iterations, samples=args.samples), **change)
            _, report = fit_garment(garment, body, spec, settings=settings)
            targets = ", ".join(f"{t.kind} {t.error_cm:.2f}" for t in report.targets)
            print(f"{template:<13} {variant:<15} {100 * report.penetration_share:>10.3f} {report.penetration_max_mm:>7.1f} "
                  f"{100 * report.blocked_share:>9.3f}  {targets}", flush=True)
            rows.append({"template": template, "fit": fit, "variant": variant, **report.to_dict()})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
