"""The settle acceptance matrix: every built-in template on the five bodies of examples/fit_bodies.py,
built (cut to the spec's words, as generate builds it), fitted, settled (re-flattened pattern,
drape to rest) and re-draped by simcheck.

Success looks like: every row READY, strain p95 <= 2 % and peak <= 8 % against the pattern, the
re-drape of the settled garment moving it < 2 mm on average. Each row is appended to ``--out`` as
soon as it is done (JSON lines), so a long run that is cut short keeps what it measured; the
thresholds in ``tailor_warp/sim/thresholds.py`` are read against the distribution it records.

Run (bodies and templates by name, or all; rows already in --out are skipped):

    python benchmarks/settle_matrix.py --out benchmarks/results/settle-matrix-cpu.jsonl [--templates tshirt,trousers] [--bodies average]
    python benchmarks/settle_matrix.py --out benchmarks/results/settle-matrix-cpu.jsonl --summary

``--summary`` prints, per drape check, the distribution over the rows (min, median, p95, max)
beside its threshold: what the thresholds are read against.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path


def _fit_bodies():
    """BODIES and FITS of examples/fit_bodies.py (the existing acceptance matrix)."""
    path = Path(__file__).resolve().parents[1] / "examples" / "fit_bodies.py"
    spec = importlib.util.spec_from_file_location("fit_bodies", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.BODIES, module.FITS


def summary(path: Path) -> str:
    """A markdown table: per check, its distribution over the rows of ``path`` and its threshold."""
    import numpy as np

    from tailor_warp.sim import DEFAULT_THRESHOLDS

    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    limits = DEFAULT_THRESHOLDS.to_dict() | {"static_equilibrium": DEFAULT_THRESHOLDS.non_static_percent,
                                             "surface_inside": DEFAULT_THRESHOLDS.surface_inside_percent, "settled": 1}
    lines = [f"{len(rows)} rows, {sum(r['verdict'] == 'READY' for r in rows)} READY", "",
             "| check | min | median | p95 | max | threshold |", "|---|---|---|---|---|---|"]
    for name in rows[0]["checks"] if rows else []:
        values = np.array([float(r["checks"][name]) for r in rows if name in r["checks"]])
        lines.append(f"| {name} | {values.min():.4g} | {np.median(values):.4g} | {np.percentile(values, 95):.4g} | "
                     f"{values.max():.4g} | {limits.get(name, '')} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="JSON-lines file the rows are appended to")
    parser.add_argument("--templates", default="all")
    parser.add_argument("--bodies", default="all")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--summary", action="store_true", help="print the distribution of every check over --out and stop")
    args = parser.parse_args()
    if args.summary:
        print(summary(Path(args.out)))
        return

    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.garments import build_garment, find_template
    from tailor_warp.sim import simcheck
    from tailor_warp.sim.settle import settle
    from tailor_warp.spec import BodySpec, GarmentSpec

    bodies_spec, fits = _fit_bodies()
    templates = list(fits) if args.templates == "all" else args.templates.split(",")
    bodies = list(bodies_spec) if args.bodies == "all" else args.bodies.split(",")
    out = Path(args.out)
    done = set()
    if out.exists():
        done = {(r["template"], r["body"]) for r in map(json.loads, out.read_text().splitlines()) if r}
    for body_name in bodies:
        body = build_body(BodySpec(**bodies_spec[body_name]))
        for template in templates:
            if (template, body_name) in done:
                continue
            started = time.perf_counter()
            fit = dict(fits.get(template, {}))
            # cut to the spec's words, then fitted, as generate does
            garment = build_garment(template, body, find_template(template).cut_words(fit) or None, device=args.device)
            spec = GarmentSpec(category=garment.category, template=template, fit=fit)
            fitted, fit_report = fit_garment(garment, body, spec, settings=FitSettings(device=args.device), progress=False)
            fit_seconds = time.perf_counter() - started
            [settled], settle_report = settle(body, [fitted], device=args.device, progress=False)
            check = simcheck(body, [settled], device=args.device, progress=False)
            g = check.report.garments[0]
            row = {
                "template": template, "body": body_name, "verdict": g.verdict, "failures": check.report.failures(),
                "checks": {c.name: c.value for c in g.checks}, "metrics": g.metrics, "fit_passed": fit_report.passed,
                "settle": settle_report.to_dict(), "simcheck_frames": check.report.frames,
                "simcheck_settled_frame": check.report.settled_frame, "seconds": {
                    "build_fit": round(fit_seconds, 1), "settle": round(settle_report.seconds, 1),
                    "simcheck": round(check.report.seconds, 1)},
            }
            with open(out, "a") as f:
                f.write(json.dumps(row) + "\n")
            print(f"{template:<17} {body_name:<14} {g.verdict:<9} p95 {row['checks'].get('strain_p95', float('nan')):.4f} "
                  f"peak {row['checks'].get('peak_strain', float('nan')):.4f} drift {row['checks'].get('drift_mean', float('nan')) * 1000:.2f} mm "
                  f"settle {settle_report.seconds:.0f} s  {'; '.join(row['failures'])}", flush=True)


if __name__ == "__main__":
    main()
