"""Where a settled garment moves when simcheck drapes it again: one template on one body built, fitted and
settled as generate does, then re-draped by simcheck; the mean motion per 5 cm of height (how far, how much of
it vertical, how much radial from the garment's axis).

    python hem_creep.py TEMPLATE BODY [PASSES]      (writes /tmp/TEMPLATE_BODY_pPASSES_STATIC_DAMP.pkl, the settled garment)

Environment variants: STATIC=m puts that static rule on the settle's drapes (the later passes keep
settle.SETTLE_STATIC_MOTION), DAMP=1/s its air damping.
"""
import dataclasses
import functools
import importlib
import os
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim import simcheck
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

settle_module = importlib.import_module("tailor_warp.sim.settle")
template, body_name = sys.argv[1], sys.argv[2]
passes = int(sys.argv[3]) if len(sys.argv) > 3 else settle_module.SETTLE_PASSES
bodies, fits = settle_matrix._fit_bodies()
body = build_body(BodySpec(**bodies[body_name]))
fit = dict(fits.get(template, {}))
g = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
fitted, _ = fit_garment(g, body, GarmentSpec(category=g.category, template=template, fit=fit), settings=FitSettings(device="cpu"), progress=False)
settings = settle_module.SETTLE
if os.environ.get("STATIC"):
    settle_module.drape = functools.partial(settle_module.drape, static_motion=float(os.environ["STATIC"]))
if os.environ.get("DAMP"):
    settings = dataclasses.replace(settings, air_damping=float(os.environ["DAMP"]))
[settled], report = settle_module.settle(body, [fitted], settings=settings, device="cpu", progress=False, passes=passes)
tag = f"{template}_{body_name.replace(' ', '_')}_p{passes}_{os.environ.get('STATIC', '')}_{os.environ.get('DAMP', '')}"
Path(f"/tmp/{tag}.pkl").write_bytes(pickle.dumps(settled))
print("settle frames", report.frames, "settled at", report.settled_frame, f"{report.seconds:.1f} s")
check = simcheck(body, [settled], device="cpu", progress=False)
p = next(iter(check.positions.values())).astype(np.float64)
d = p[-1] - p[0]
print("frames", len(p) - 1, f"drift mean {np.linalg.norm(d, axis=1).mean() * 1e3:.2f} mm")
y = p[0][:, 1]
outward = p[0][:, [0, 2]] - p[0][:, [0, 2]].mean(axis=0)
outward /= np.linalg.norm(outward, axis=1, keepdims=True)
radial = np.einsum("ij,ij->i", d[:, [0, 2]], outward)
for low in np.arange(y.min(), y.max(), 0.05):
    m = (y >= low) & (y < low + 0.05)
    if m.any():
        print(f"y {low:.2f}: n {m.sum():5d} |d| {np.linalg.norm(d[m], axis=1).mean() * 1e3:5.2f} dy {d[m, 1].mean() * 1e3:+6.2f} "
              f"radial {radial[m].mean() * 1e3:+6.2f} mm")
for garment in check.report.garments:
    print(garment.verdict, {c.name: round(c.value, 5) for c in garment.checks if c.name in ("drift_mean", "strain_p95", "peak_strain")})
