"""Templates fitted to five body shapes (Tailor's "same template, different bodies").

Each template is built for each body (graded by its measurements), then fitted with the same fit
words, which resolve against each body's own landmarks: a knee-length hem sits at each body's
knee. ``--templates all`` runs every built-in template with a spec suited to it (``FITS``), the
acceptance table. Success looks like: every row passes the fit's verdict
(:mod:`tailor_warp.fit.verdict`, measured apart from the loss): penetration at most 0.1 % of
samples, every hem vertex and each cuff within 1.5 cm of its target, no angle under 15 degrees,
no flipped faces, the mirror image within 5 mm. Target errors are the worst hem vertex's or cuff's;
the hem's spread follows in brackets.

Run:

    python examples/fit_bodies.py [--templates dress_aline_maxi] [--fit '{"length": "midi"}'] [--iterations 600]
    python examples/fit_bodies.py --templates all --json table.json
    python examples/fit_bodies.py --library LIB --templates my_shirt,my_skirt --settle --simcheck

``--library`` adds user template libraries (garments made by ``tailor templates import``, which
are retargeted to each body); ``--settle`` settles each garment whose fit passed, as ``tailor fit``
and ``tailor generate`` do (:mod:`tailor_warp.sim.settle`); ``--simcheck`` drapes each garment
(settled, or as fitted) and prints its verdict.
"""

from __future__ import annotations

import argparse
import json

BODIES = {  # BodySpec fields
    "average": {},
    "tall slim": {"height_cm": 188.0, "phenotypes": {"weight": 0.25}},
    "short heavy": {"height_cm": 155.0, "phenotypes": {"weight": 0.85}},
    "muscular male": {"phenotypes": {"gender": 0.0, "muscle": 0.9}},
    "older female": {"age_years": 70.0, "phenotypes": {"gender": 1.0, "weight": 0.6}},
}

# a spec per built-in template for the table: hem and sleeve words where the template has them
FITS = {
    "tshirt": {"length": "hip", "sleeve": "elbow"},
    "longsleeve": {"length": "hip", "sleeve": "three-quarter"},
    "tanktop": {"length": "hip", "ease": "fitted"},
    "hoodie": {"length": "thigh", "sleeve": "long"},
    "trousers": {"length": "ankle"},
    "shorts": {"length": "above-knee"},
    "skirt_pencil": {"length": "knee"},
    "skirt_aline": {"length": "midi", "flare": "a-line"},
    "skirt_circle": {"length": "mini"},
    "dress_sheath": {"length": "knee"},
    "dress_aline_maxi": {"length": "midi", "ease": "regular"},
    "jumpsuit": {"length": "ankle", "sleeve": "short"},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--templates", default="dress_aline_maxi", help="comma-separated names, or 'all'")
    parser.add_argument("--fit", help="GarmentSpec.fit as JSON (default: FITS[template])")
    parser.add_argument("--bodies", default="all", help=f"comma-separated names of {', '.join(BODIES)}, or 'all'")
    parser.add_argument("--iterations", type=int, default=600)
    parser.add_argument("--samples", type=int, help="default: the fit's own (5000 on the CPU, 50000 on CUDA)")
    parser.add_argument("--library", action="append", default=[], metavar="DIR", help="a user template library (repeatable)")
    parser.add_argument("--settle", action="store_true", help="settle each garment whose fit passed, as 'tailor fit' does")
    parser.add_argument("--simcheck", action="store_true", help="also drape each garment and print simcheck's verdict")
    parser.add_argument("--json", help="also write the reports to this file")
    args = parser.parse_args()

    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.garments import build_garment
    from tailor_warp.spec import BodySpec, GarmentSpec

    templates = list(FITS) if args.templates == "all" else args.templates.split(",")
    names = list(BODIES) if args.bodies == "all" else args.bodies.split(",")
    bodies = {name: build_body(BodySpec(**BODIES[name])) for name in names}
    rows = []
    print(f"{'template':<17} {'body':<14} {'height m':>8} {'pen >2mm %':>10} {'min angle':>9} {'flipped':>7} {'s':>6}  "
          "targets (error cm)")
    for template in templates:
        fit = json.loads(args.fit) if args.fit else FITS.get(template, {})
        for name, body in bodies.items():
            garment = build_garment(template, body, library_dirs=args.library)
            spec = GarmentSpec(category=garment.category, template=template, fit=dict(fit))
            fitted, report = fit_garment(garment, body, spec, settings=FitSettings(iterations=args.iterations, samples=args.samples))
            targets = ", ".join(f"{t.kind} {t.error_cm:.2f}" + (f" ({t.spread_cm:.2f})" if t.kind == "hem_height" else "")
                                for t in report.targets)
            verdict = "pass" if report.passed else "FAIL " + "; ".join(report.failures())
            settled = None
            if args.settle and report.passed:  # as 'tailor fit': a failed fit is delivered as fitted
                from tailor_warp.sim.settle import settle

                [fitted], settled = settle(body, [fitted], progress=False)
                verdict += f"  settled {settled.settled_frame}"
            sim = None
            if args.simcheck:
                from tailor_warp.sim import simcheck

                sim = simcheck(body, [fitted], progress=False).report
                verdict += f"  simcheck {sim.verdict}" + (": " + "; ".join(sim.failures()) if not sim.ready else "")
            print(f"{template:<17} {name:<14} {body.measurements['height']:>8.3f} {100 * report.penetration_share:>10.3f} "
                  f"{report.min_angle_after_deg:>9.1f} {report.flipped_faces:>7} {report.seconds:>6.0f}  {targets}  {verdict}",
                  flush=True)
            rows.append({"body": name, "body_spec": BODIES[name], **report.to_dict(),
                         **({"settle": settled.to_dict()} if settled is not None else {}),
                         **({"simcheck": sim.to_dict()} if sim is not None else {})})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
