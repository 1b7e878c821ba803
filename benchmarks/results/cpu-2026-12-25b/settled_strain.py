"""A template built, fitted and settled on one body of examples/fit_bodies.py (as settle_matrix.py does, without
simcheck's re-drape), pickled, and its strain against the delivered pattern per panel.

Usage: python settled_strain.py TEMPLATE [BODY] [TAG]: writes TEMPLATE_BODY_TAG.pkl in the working folder (reused
when there) for sleeve_cuts.py and ../cpu-2026-12-24-f/strain_picture.py. Output: settled_strain.txt.
"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.flatten import pattern_strain
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

template = sys.argv[1]
body_name = sys.argv[2] if len(sys.argv) > 2 else "average"
tag = sys.argv[3] if len(sys.argv) > 3 else "settled"
bodies, fits = settle_matrix._fit_bodies()
body = build_body(BodySpec(**bodies[body_name]))
path = Path(f"{template}_{body_name.replace(' ', '_')}_{tag}.pkl")
if path.exists():
    g = pickle.loads(path.read_bytes())
else:
    fit = dict(fits.get(template, {}))
    built = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
    fitted, _ = fit_garment(built, body, GarmentSpec(category=built.category, template=template, fit=fit),
                            settings=FitSettings(device="cpu"), progress=False)
    [g], _ = settle(body, [fitted], device="cpu", progress=False)
    path.write_bytes(pickle.dumps(g))
strain = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
print(f"{template} on {body_name} ({tag}): p95 {np.percentile(strain, 95) * 100:.2f} % peak {strain.max() * 100:.2f} %")
for k, name in enumerate(g.panels):
    s = strain[np.asarray(g.panel_of_face) == k]
    print(f"  {name}: {len(s)} faces, median {np.median(s) * 100:.2f} %, p95 {np.percentile(s, 95) * 100:.2f} %, max {s.max() * 100:.2f} %")
