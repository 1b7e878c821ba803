"""One row of the settle matrix with the settled garment kept: built (cut to the spec's words), fitted, settled and
re-draped by simcheck as benchmarks/settle_matrix.py does it, with the manifest's back darts or none.

    python dart_trial.py TEMPLATE BODY [DEPTH]    (DEPTH -1: no back darts; writes /tmp/s37/dart_TEMPLATE_BODY_DEPTH.pkl)

Prints the re-flatten of the fitted shape, the settle's passes and last flatten report, and simcheck's verdict.
The first trial (plain_mean_trials.txt, "darts cut by the trial itself") cut the slits in this script, before
tailor_warp/garments/darts.py existed.
"""
import importlib
import pickle
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.flatten import flattened_pattern
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim import simcheck
from tailor_warp.spec import BodySpec, GarmentSpec

settle_module = importlib.import_module("tailor_warp.sim.settle")
template, body_name = sys.argv[1], sys.argv[2]
depth = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
bodies, fits = settle_matrix._fit_bodies()
body = build_body(BodySpec(**bodies[body_name]))
fit = dict(fits.get(template, {}))
words = dict(find_template(template).cut_words(fit) or {})
if depth < 0:
    words["back_darts"] = 0.0
built = build_garment(template, body, words or None, device="cpu")
fitted, _ = fit_garment(built, body, GarmentSpec(category=built.category, template=template, fit=fit), settings=FitSettings(device="cpu"),
                        progress=False)
_, flatten = flattened_pattern(fitted, fitted.pattern_uv)
print("fresh flatten of the fitted shape", {k: round(v, 4) for k, v in flatten.to_dict().items() if k.startswith(("strain", "compress"))})
[settled], report = settle_module.settle(body, [fitted], device="cpu", progress=False)
Path(f"/tmp/s37/dart_{template}_{body_name.replace(' ', '_')}_{depth}.pkl").write_bytes(pickle.dumps(settled))
print("settle frames", report.frames, "settled at", report.settled_frame, f"{report.seconds:.1f} s", report.garments[settled.name]["flatten"])
check = simcheck(body, [settled], device="cpu", progress=False)
for garment in check.report.garments:
    print(garment.verdict, {c.name: round(c.value, 5) for c in garment.checks if c.name in ("drift_mean", "strain_p95", "peak_strain")})
