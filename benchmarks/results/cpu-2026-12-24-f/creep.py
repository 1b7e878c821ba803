"""Does a settled skirt's slow slide in the re-drape stop? Mean per-frame displacement over a long re-drape."""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.garments import build_garment, find_template
from tailor_warp.sim import simcheck
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

bodies, fits = settle_matrix._fit_bodies()
t = sys.argv[1]
body = build_body(BodySpec())
pkl = Path(f"{t}_settled.pkl")
if pkl.exists():
    settled = pickle.loads(pkl.read_bytes())
else:
    fit = dict(fits.get(t, {}))
    g = build_garment(t, body, find_template(t).cut_words(fit) or None, device="cpu")
    f, _ = fit_garment(g, body, GarmentSpec(category=g.category, template=t, fit=fit), settings=FitSettings(device="cpu"), progress=False)
    [settled], rep = settle(body, [f], device="cpu", progress=False)
    pkl.write_bytes(pickle.dumps(settled))
settings = DrapeSettings(frames=240, stop_when_settled=False, gravity_ramp_frames=0)
res = simcheck(body, [settled], settings=settings, device="cpu", progress=False)
p = next(iter(res.positions.values())).astype(np.float64)
step = np.linalg.norm(np.diff(p, axis=0), axis=2).mean(axis=1)  # mean per-frame displacement
drift = np.linalg.norm(p - p[0], axis=2).mean(axis=1)
for k in (10, 20, 30, 45, 55, 70, 90, 120, 150, 180, 210, 239):
    print(f"{t} frame {k:3d}: mean step {step[k - 1] * 1000:.4f} mm/frame, mean drift from start {drift[k] * 1000:.2f} mm, lowest y {p[k][:, 1].min():.4f}")
