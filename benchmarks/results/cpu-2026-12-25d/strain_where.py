"""Where a settled garment strains against its pattern: p95 per panel and per 5 cm of height, the share of
the worst 5 % of triangles in each, and the waistband's own strain.

    python strain_where.py SETTLED.pkl   (a pickle hem_creep.py wrote)
"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.flatten import pattern_strain
from tailor_warp.waistband import interfaced_faces

g = pickle.loads(Path(sys.argv[1]).read_bytes())
strain = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
worst = strain >= np.percentile(strain, 95)
band = interfaced_faces(g)
print(f"p95 {np.percentile(strain, 95):.4f}")
if band is not None:
    print(f"band: {band.sum()} faces, strain p50 {np.median(strain[band]):.4f} max {strain[band].max():.4f}, "
          f"{(worst & band).sum() / worst.sum():.2f} of the worst 5 %")
for p, name in enumerate(g.panels):
    m = g.panel_of_face == p
    print(f"{name:16s} {m.sum():5d} faces p95 {np.percentile(strain[m], 95):.4f}, {(worst & m).sum() / worst.sum():.2f} of the worst 5 %")
y = np.asarray(g.vertices)[g.faces].mean(axis=1)[:, 1]
for low in np.arange(y.min(), y.max(), 0.05):
    m = (y >= low) & (y < low + 0.05)
    if m.any():
        print(f"y {low:.2f}: {m.sum():5d} faces p95 {np.percentile(strain[m], 95):.4f}, {(worst & m).sum() / worst.sum():.2f} of the worst 5 %")
