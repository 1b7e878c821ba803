"""Tried, not kept: the re-flatten with each seam at the mean of its two sides' free-ARAP lengths, against
the settle's rule (every seam at its 3D length), on settled pickles. Usage: python mean_free_seams.py PKL ..."""
import pickle
import sys
from pathlib import Path

import numpy as np

import tailor_warp.flatten as F
from tailor_warp.arap import arap_uv
from tailor_warp.sewing import garment_seams, panel_outlines


def variant(garment):
    old = np.asarray(garment.pattern_uv, dtype=np.float64)
    n_uv = len(old)
    into = F.vertex_of_uv(garment.faces, garment.uv_faces, n_uv)
    points = np.asarray(garment.vertices, dtype=np.float64)[into]
    seams = garment_seams(garment)
    outlines = panel_outlines(garment.uv_faces, garment.panel_of_face, len(garment.panels))
    frees, useds = {}, {}
    for p in range(len(garment.panels)):
        tri = np.asarray(garment.uv_faces)[garment.panel_of_face == p]
        used, local = np.unique(tri, return_inverse=True)
        faces = local.reshape(-1, 3).astype(np.int64)
        pts = np.ascontiguousarray(points[used])
        free = F._rotated_onto(arap_uv(pts, faces, np.array([0]), old[used][[0]], old[used], F.ARAP_ITERATIONS), old[used])
        frees[p], useds[p] = (free, faces, pts), used
    free_uv = old.copy()
    for p, (free, _, _) in frees.items():
        free_uv[useds[p]] = free
    # each sewn pattern edge: the mean of its two sides' free lengths
    seam_length = {}
    la = np.linalg.norm(free_uv[seams.a[:, 0]] - free_uv[seams.a[:, 1]], axis=1)
    lb = np.linalg.norm(free_uv[seams.b[:, 0]] - free_uv[seams.b[:, 1]], axis=1)
    mean = 0.5 * (la + lb)
    for side in (seams.a, seams.b):
        for (i, j), L in zip(side.tolist(), mean):
            seam_length[(min(i, j), max(i, j))] = float(L)
    new = old.copy()
    for p, (free, faces, pts) in frees.items():
        used = useds[p]
        position = {int(u): k for k, u in enumerate(used)}
        fixed, fixed_uv = [], []
        for loop in outlines[p]:
            ring = [position[int(u)] for u in loop]
            pairs = [(min(a, b), max(a, b)) for a, b in zip(loop.tolist(), np.roll(loop, -1).tolist())]
            sewn = np.array([key in seam_length for key in pairs])
            free_len = np.linalg.norm(np.roll(free[ring], -1, axis=0) - free[ring], axis=1)
            target = np.array([seam_length.get(key, length) for key, length in zip(pairs, free_len)])
            fixed += ring
            fixed_uv.append(F._redrawn_outline(free[ring], target, sewn))
        new[used] = arap_uv(pts, faces, np.array(fixed, dtype=np.int64), np.concatenate(fixed_uv), free, F.ARAP_ITERATIONS)
    return new

for path in sys.argv[1:]:
    g = pickle.loads(Path(path).read_bytes())
    cur, rep = F.flattened_pattern(g)
    new = variant(g)
    for name, pat in (("3D lengths", cur), ("mean free", new)):
        s = F.pattern_strain(g.vertices, g.faces, g.uv_faces, pat)
        per = " ".join(f"{n} {np.percentile(s[g.panel_of_face == p], 95)*100:.2f}" for p, n in enumerate(g.panels))
        print(path.split("/")[-1], f"{name:10s} p95 {np.percentile(s,95)*100:.2f} % peak {s.max()*100:.2f} %   {per}")
