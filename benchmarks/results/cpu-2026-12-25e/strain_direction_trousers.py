"""Which way a settled garment strains, per 3 cm of height from the seat up: how many triangles stretch over
2 %, the direction of their largest stretch in the pattern (degrees from u), and whether it is shear (the
least stretch below 1 by as much, the area kept) or stretch.

    python strain_direction_trousers.py SETTLED.pkl
"""
import pickle
import sys
from pathlib import Path

import numpy as np

g = pickle.loads(Path(sys.argv[1]).read_bytes())
v = np.asarray(g.vertices); f = np.asarray(g.faces); uvf = np.asarray(g.uv_faces); P = np.asarray(g.pattern_uv)
names = list(g.panel_names) if hasattr(g, "panel_names") else None
e1 = v[f[:, 1]] - v[f[:, 0]]; e2 = v[f[:, 2]] - v[f[:, 0]]
p1 = P[uvf[:, 1]] - P[uvf[:, 0]]; p2 = P[uvf[:, 2]] - P[uvf[:, 0]]
X = np.stack([e1, e2], axis=2)           # (F,3,2)
Pm = np.stack([p1, p2], axis=2)          # (F,2,2)
F = X @ np.linalg.inv(Pm)                # (F,3,2)
U, S, Vt = np.linalg.svd(F)
smax = S[:, 0]; dirp = Vt[:, 0, :]       # pattern-space direction of max stretch
y = v[f].mean(axis=1)[:, 1]
pof = np.asarray(g.panel_of_face)
print("panels", getattr(g, "panels", None) and g.panels)
for low in np.arange(0.80, 1.06, 0.03):
    m = (y >= low) & (y < low + 0.03) & (smax > 1.02)
    allm = (y >= low) & (y < low + 0.03)
    if allm.any():
        ang = np.degrees(np.arctan2(np.abs(dirp[m, 1]), np.abs(dirp[m, 0]))) if m.any() else np.array([np.nan])
        print(f"y {low:.2f}: n {allm.sum()} stretched>2% {m.sum()} ({m.mean() if False else m.sum()/allm.sum():.2f}); angle from pattern u median {np.median(ang):.0f} deg; smax p95 {np.percentile(smax[allm],95):.4f} smin p5 {np.percentile(S[allm,1],5):.4f}")
print("---")
for low in (0.89, 0.95, 1.01):
    m = (y >= low) & (y < low + 0.03) & (smax > 1.03)
    ang = np.degrees(np.arctan2(np.abs(dirp[m, 1]), np.abs(dirp[m, 0])))
    print(low, np.histogram(ang, bins=[0, 15, 30, 45, 60, 75, 90])[0], "smin of those p10/50/90", np.percentile(S[m, 1], [10, 50, 90]).round(4), "area ratio p50", np.median(S[m,0]*S[m,1]).round(4))
    for p in range(4):
        mp = m & (pof == p)
        print("   panel", g.panels[p], mp.sum())
