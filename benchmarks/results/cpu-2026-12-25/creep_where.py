"""Where a settled skirt still moves when draped again: per height band, the mean displacement from the
re-drape's first frame split into down (-y), inward (toward the body's axis) and around, at two frames.
Usage (from a scratch folder; it writes TEMPLATE_settled.pkl there and reuses it):
    python benchmarks/results/cpu-2026-12-25/creep_where.py TEMPLATE [FRAMES]"""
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
frames = int(sys.argv[2]) if len(sys.argv) > 2 else 240
body = build_body(BodySpec())
pkl = Path(f"{t}_settled.pkl")
if pkl.exists():
    settled = pickle.loads(pkl.read_bytes())
else:
    fit = dict(fits.get(t, {}))
    g = build_garment(t, body, find_template(t).cut_words(fit) or None, device="cpu")
    f, _ = fit_garment(g, body, GarmentSpec(category=g.category, template=t, fit=fit), settings=FitSettings(device="cpu"), progress=False)
    [settled], _ = settle(body, [f], device="cpu", progress=False)
    pkl.write_bytes(pickle.dumps(settled))
res = simcheck(body, [settled], settings=DrapeSettings(frames=frames, stop_when_settled=False, gravity_ramp_frames=0),
               device="cpu", progress=False)
p = next(iter(res.positions.values())).astype(np.float64)
y = p[0][:, 1]
axis = np.array([np.median(p[0][:, 0]), 0.0, np.median(p[0][:, 2])])
radial = (p[0] - axis) * [1, 0, 1]
radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-9)
for k in (55, frames - 1):
    d = p[k] - p[0]
    down, inward = -d[:, 1], -np.einsum("ij,ij->i", d, radial)
    around = np.linalg.norm(d - (-down)[:, None] * [0, 1, 0] + inward[:, None] * radial, axis=1)
    print(f"frame {k}: mean |d| {np.linalg.norm(d, axis=1).mean() * 1000:.2f} mm")
    for lo in np.arange(np.floor(y.min() * 20) / 20, y.max(), 0.05):
        m = (y >= lo) & (y < lo + 0.05)
        if m.any():
            print(f"  y {lo:.2f}-{lo + 0.05:.2f} ({m.sum():5d} vertices): |d| {np.linalg.norm(d[m], axis=1).mean() * 1000:6.2f} mm,"
                  f" down {down[m].mean() * 1000:6.2f}, inward {inward[m].mean() * 1000:6.2f}, around {around[m].mean() * 1000:6.2f}")
