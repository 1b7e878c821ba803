"""How the lowest fifth of a settled garment moves in a re-drape, every 10 frames: its mean displacement
vector, the tangential part round the garment's axis, and the mean distance.

    python sway.py SETTLED.pkl BODY [FRAMES]   (a pickle hem_creep.py wrote; FRAMES: run that many, not stopping when settled)
"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.sim import simcheck
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.spec import BodySpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

settled = pickle.loads(Path(sys.argv[1]).read_bytes())
bodies, _ = settle_matrix._fit_bodies()
body = build_body(BodySpec(**bodies[sys.argv[2]]))
frames = int(sys.argv[3]) if len(sys.argv) > 3 else 0
extra = {"settings": DrapeSettings(frames=frames, stop_when_settled=False)} if frames else {}
check = simcheck(body, [settled], device="cpu", progress=False, **extra)
p = next(iter(check.positions.values())).astype(np.float64)
low = p[0][:, 1] < np.percentile(p[0][:, 1], 20)
outward = p[0][low][:, [0, 2]] - p[0][:, [0, 2]].mean(axis=0)
outward /= np.linalg.norm(outward, axis=1, keepdims=True)
around = np.stack([-outward[:, 1], outward[:, 0]], axis=1)
for k in [*range(0, len(p), 10), len(p) - 1]:
    d = p[k][low] - p[0][low]
    print(k, "mean vector (mm)", np.round(d.mean(axis=0) * 1e3, 2), "tangential", round(float(np.einsum("ij,ij->i", d[:, [0, 2]], around).mean() * 1e3), 2),
          "|d|", round(float(np.linalg.norm(d, axis=1).mean() * 1e3), 2))
