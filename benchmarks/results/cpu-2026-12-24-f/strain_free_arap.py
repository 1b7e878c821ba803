"""Per panel: the settled garment's strain against its pattern, against each panel flattened alone (free ARAP,
200 sweeps), and with the settle's re-flatten; with a panel name, the free strain binned over the panel.
Usage: python strain_free_arap.py TEMPLATE_settled.pkl [PANEL] (the pickle strain_where.py writes)."""
import itertools
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.arap import arap_uv
from tailor_warp.flatten import flattened_pattern, pattern_strain, vertex_of_uv
from tailor_warp.mesh import triangle_strain

g = pickle.loads(Path(sys.argv[1]).read_bytes())
n_uv = len(g.pattern_uv)
into = vertex_of_uv(g.faces, g.uv_faces, n_uv)
points = np.asarray(g.vertices, dtype=np.float64)[into]
old = np.asarray(g.pattern_uv, dtype=np.float64)
s_now = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
new, rep = flattened_pattern(g)
s_re = pattern_strain(g.vertices, g.faces, g.uv_faces, new)


def alone(p: int):
    """Panel p's local faces, its pattern points and each triangle's strain flattened alone (200 ARAP sweeps)."""
    tri = np.asarray(g.uv_faces)[g.panel_of_face == p]
    used, local = np.unique(tri, return_inverse=True)
    faces = local.reshape(-1, 3).astype(np.int64)
    pts = np.ascontiguousarray(points[used])
    free = arap_uv(pts, faces, np.array([0]), old[used][[0]], old[used], 200)
    return faces, old[used], triangle_strain(np.column_stack([free, np.zeros(len(free))]), pts, faces)


for p, name in enumerate(g.panels):
    _, _, s = alone(p)
    m = g.panel_of_face == p
    print(f"{name:12s} free ARAP p95 {np.percentile(s,95)*100:5.2f} % max {s.max()*100:5.2f} %   delivered-vs-pattern p95 {np.percentile(s_now[m],95)*100:5.2f} %  re-flattened p95 {np.percentile(s_re[m],95)*100:5.2f} %")
if len(sys.argv) > 2:
    faces, flat, s = alone(g.panels.index(sys.argv[2]))
    c = flat[faces].mean(axis=1)
    print("pattern u range", flat[:, 0].min().round(3), flat[:, 0].max().round(3), "v range", flat[:, 1].min().round(3), flat[:, 1].max().round(3))
    vs = np.linspace(c[:, 1].min(), c[:, 1].max(), 9)
    us = np.linspace(c[:, 0].min(), c[:, 0].max(), 9)
    for v0, v1 in itertools.pairwise(vs):
        row = []
        for u0, u1 in itertools.pairwise(us):
            m = (c[:, 1] >= v0) & (c[:, 1] < v1) & (c[:, 0] >= u0) & (c[:, 0] < u1)
            row.append(f"{np.percentile(s[m], 90)*100:5.1f}" if m.sum() > 3 else "    .")
        print(f"v {v0:+.3f}", " ".join(row))
