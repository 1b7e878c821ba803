"""Darts as slits (tried, not kept): two slits per panel cut down from the waistband (at 1/4 and 3/4 of its
width, DEPTH m along -v, along mesh edges), each a seam of the panel to itself with both sides on the same
3D vertices; then the fitted garment re-flattened, so the darts open as wide as its shape asks.
Usage, on a pickle written by waistband_stages.py:
    python tried_slit_darts.py TEMPLATE_fitted.pkl DEPTH"""
import dataclasses
import pickle
import sys
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import tailor_warp.flatten as F
from tailor_warp.flatten import vertex_of_uv


def band_pattern_length(g) -> float:
    corner = {}
    for f, u in zip(np.asarray(g.faces), np.asarray(g.uv_faces)):
        for k in range(3):
            corner[(f[k], f[(k + 1) % 3])] = (u[k], u[(k + 1) % 3])
    p = np.asarray(g.pattern_uv)
    return float(sum(np.linalg.norm(p[corner.get((a, b), corner.get((b, a)))[0]] - p[corner.get((a, b), corner.get((b, a)))[1]])
                     for loop in g.boundaries["waist"] for a, b in zip(loop, np.roll(loop, -1))))


def slit(g, path):
    """uv points of ``path`` (top ... apex) split: faces left of the path get new uv points (apex kept)."""
    uvf = np.asarray(g.uv_faces).copy()
    P, uv = np.asarray(g.pattern_uv), np.asarray(g.uv)
    new_p, new_u = [], []
    path = list(path)
    d = P[path[-1]] - P[path[0]]
    for k, v in enumerate(path[:-1]):
        rows, cols = np.nonzero(uvf == v)
        # side of each incident face: its centroid against the path's line
        ext = np.vstack([P] + ([np.array(new_p)] if new_p else []))
        c = ext[uvf[rows]].mean(axis=1) - P[path[0]]
        left = (d[0] * c[:, 1] - d[1] * c[:, 0]) > 0
        idx = len(P) + len(new_p)
        new_p.append(P[v]); new_u.append(uv[v])
        uvf[rows[left], cols[left]] = idx
    return dataclasses.replace(g, uv_faces=uvf, pattern_uv=np.vstack([P, new_p]), uv=np.vstack([uv, new_u]))

def dart_paths(g, depth, fractions=(0.25, 0.75)):
    P = np.asarray(g.pattern_uv); uvf = np.asarray(g.uv_faces)
    v_of = vertex_of_uv(g.faces, uvf, len(P))
    waist = np.zeros(len(g.vertices), bool); waist[np.concatenate(g.boundaries["waist"])] = True
    paths = []
    for p in range(len(g.panels)):
        tri = uvf[g.panel_of_face == p]
        pts = np.unique(tri)
        top = pts[waist[v_of[pts]]]
        e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
        w = np.linalg.norm(P[e[:, 0]] - P[e[:, 1]], axis=1)
        n = len(P)
        A = coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
        u0, u1 = P[top, 0].min(), P[top, 0].max()
        for f in fractions:
            t = top[np.argmin(np.abs(P[top, 0] - (u0 + f * (u1 - u0))))]
            goal = P[t] + [0.0, -depth]
            interior = np.setdiff1d(pts, top)
            a = interior[np.argmin(np.linalg.norm(P[interior] - goal, axis=1))]
            _, pred = dijkstra(A, indices=t, return_predecessors=True)
            path = [a]
            while path[-1] != t:
                path.append(pred[path[-1]])
            paths.append(path[::-1])
    return paths


if __name__ == "__main__":
    g = pickle.loads(Path(sys.argv[1]).read_bytes())
    depth = float(sys.argv[2])
    for p in dart_paths(g, depth):
        g = slit(g, p)
    band3d = sum(np.linalg.norm(np.roll(g.vertices[l], -1, 0) - g.vertices[l], axis=1).sum() for l in g.boundaries["waist"])
    new, rep = F.flattened_pattern(g, g.pattern_uv.copy())
    h = dataclasses.replace(g, pattern_uv=new)
    print("slits", depth, "compression p95", rep.compression_p95, "band 3D", band3d, "band pattern", band_pattern_length(h), "areas", rep.area_change, "strain p95", rep.strain_p95, "peak", rep.strain_peak, "seam mismatch", rep.seam_mismatch_max)
