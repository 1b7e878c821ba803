"""Where the settled garment strains against its pattern: per-face strain binned by height and turn."""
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

bodies, fits = settle_matrix._fit_bodies()
template = sys.argv[1]
body = build_body(BodySpec(**bodies["average"]))
fit = dict(fits.get(template, {}))
g = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
spec = GarmentSpec(category=g.category, template=template, fit=fit)
fitted, rep = fit_garment(g, body, spec, settings=FitSettings(device="cpu"), progress=False)
[settled], srep = settle(body, [fitted], device="cpu", progress=False)
Path(f"{template}_settled.pkl").write_bytes(pickle.dumps(settled))
s = pattern_strain(settled.vertices, settled.faces, settled.uv_faces, settled.pattern_uv)
print(template, "p95", np.percentile(s, 95), "peak", s.max(), srep.to_dict()["garments"][settled.name]["flatten"])
c = settled.vertices[settled.faces].mean(axis=1)
y = c[:, 1]
ang = np.degrees(np.arctan2(c[:, 0], c[:, 2]))  # 0 front, 90 body's left
hot = s > np.percentile(s, 95)
print("heights of the hottest 5 %:", np.percentile(y[hot], [5, 25, 50, 75, 95]).round(3), "garment y range", y.min().round(3), y.max().round(3))
for lo in np.arange(np.floor(y.min()*20)/20, y.max(), 0.05):
    m = (y >= lo) & (y < lo + 0.05)
    if m.sum() == 0: continue
    row = []
    for a0 in range(-180, 180, 30):
        mm = m & (ang >= a0) & (ang < a0 + 30)
        row.append(f"{np.percentile(s[mm], 90)*100:5.1f}" if mm.sum() > 3 else "    .")
    print(f"y {lo:.2f}  ", " ".join(row))
print("columns: turn from", list(range(-180, 180, 30)), "(0 = front, 90 = body's left, +-180 back)")
for p, name in enumerate(settled.panels):
    m = settled.panel_of_face == p
    print(name, "p95", np.percentile(s[m], 95).round(4), "max", s[m].max().round(4))
