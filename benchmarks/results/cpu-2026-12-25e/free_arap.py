"""Each panel of a settled garment flattened on its own by ARAP (one point pinned, no seam or outline held):
the least strain a flattening of that shape, panel by panel, leaves.

    python free_arap.py SETTLED.pkl
"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.arap import arap_uv
from tailor_warp.flatten import vertex_of_uv
from tailor_warp.mesh import principal_stretches

g = pickle.loads(Path(sys.argv[1]).read_bytes())
old = np.asarray(g.pattern_uv); sewn_into = vertex_of_uv(g.faces, g.uv_faces, len(old))
points = np.asarray(g.vertices)[sewn_into]
pof = np.asarray(g.panel_of_face)
for p in range(len(g.panels)):
    tri = np.asarray(g.uv_faces)[pof == p]
    used, local = np.unique(tri, return_inverse=True); faces = local.reshape(-1, 3)
    pts = points[used]
    for it in (60, 300):
        free = arap_uv(np.ascontiguousarray(pts), faces.astype(np.int64), np.array([0]), old[used][[0]], old[used], it)
        S = principal_stretches(free[faces], pts[faces])
        s = S[:, 0] - 1
        print(g.panels[p], it, f"free ARAP p95 {np.percentile(s,95):.4f} max {s.max():.4f} compress p95 {np.percentile(1-S[:,1],95):.4f}")
