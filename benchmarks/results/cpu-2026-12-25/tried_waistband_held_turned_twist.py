"""The signed motion of a settled garment re-draped for FRAMES frames, per 10 cm of height: mean displacement
(x, y, z) and mean twist about the vertical axis. Usage: python tried_waistband_held_turned_twist.py PICKLE FRAMES"""
import pickle
import sys
import warnings
from pathlib import Path

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.sim import simcheck
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.spec import BodySpec

warnings.filterwarnings("ignore")
body = build_body(BodySpec())
s = pickle.loads(Path(sys.argv[1]).read_bytes())
frames = int(sys.argv[2])
res = simcheck(body, [s], settings=DrapeSettings(frames=frames, stop_when_settled=False, gravity_ramp_frames=0), device="cpu", progress=False)
p = next(iter(res.positions.values())).astype(np.float64)
a, b = p[0], p[-1]
c = a[:, [0, 2]].mean(0)
ang = np.arctan2(b[:, 2] - c[1], b[:, 0] - c[0]) - np.arctan2(a[:, 2] - c[1], a[:, 0] - c[0])
ang = (ang + np.pi) % (2 * np.pi) - np.pi
r = np.linalg.norm(a[:, [0, 2]] - c, axis=1)
for y0 in np.arange(0.3, 1.1, 0.1):
    m = (a[:, 1] >= y0) & (a[:, 1] < y0 + 0.1)
    if m.any():
        d = (b - a)[m].mean(0) * 1000
        print(f"y {y0:.1f}: mean d (x,y,z) {d[0]:6.2f} {d[1]:6.2f} {d[2]:6.2f} mm; mean twist {np.degrees(ang[m]).mean():6.3f} deg = {np.mean(ang[m] * r[m]) * 1000:6.2f} mm")
