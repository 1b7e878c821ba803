"""Where a skirt's waistband sits and how long it is: built, fitted and settled, on the average body.

    python band_length.py TEMPLATE   (prints, per stage, the band's 3D length, its mean height, its gap to the
                                      body (p10/50/90), and the strain against the garment's pattern at its top
                                      3 cm and elsewhere; writes /tmp/TEMPLATE_band.pkl)
"""
import pickle
import sys
from pathlib import Path

import numpy as np
import trimesh

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.flatten import pattern_strain
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

template = sys.argv[1]
_, fits = settle_matrix._fit_bodies()
body = build_body(BodySpec())
fit = dict(fits.get(template, {}))
built = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
fitted, _ = fit_garment(built, body, GarmentSpec(category=built.category, template=template, fit=fit), settings=FitSettings(device="cpu"),
                        progress=False)
[settled], report = settle(body, [fitted], device="cpu", progress=False)
Path(f"/tmp/{template}_band.pkl").write_bytes(pickle.dumps((built, fitted, settled)))
skin = trimesh.Trimesh(body.vertices, body.faces, process=False)
for stage, g in (("built", built), ("fitted", fitted), ("settled", settled)):
    loop = np.asarray(g.boundaries["waist"][0])
    v = np.asarray(g.vertices)
    length = np.linalg.norm(v[np.roll(loop, -1)] - v[loop], axis=1).sum()
    gap = trimesh.proximity.closest_point(skin, v[loop])[1]
    y = v[loop, 1].mean()
    strain = pattern_strain(v, g.faces, g.uv_faces, g.pattern_uv)
    top = v[g.faces].mean(axis=1)[:, 1] > y - 0.03
    print(f"{stage:8s} band {length * 1e3:.1f} mm at y {y:.3f} m, gap p10/50/90 {' '.join(f'{x * 1e3:.1f}' for x in np.percentile(gap, [10, 50, 90]))} mm, "
          f"strain top 3 cm p50 {np.median(strain[top]):.4f} max {strain[top].max():.4f}, below p95 {np.percentile(strain[~top], 95):.4f}")
print("settle frames", report.frames, "settled at", report.settled_frame, f"{report.seconds:.1f} s")
