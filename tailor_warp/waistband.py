"""A waistband: the finished top edge that holds a skirt or a pair of trousers up.

A waistband holds a garment up by being shorter than the hips below it, and by not stretching: it
is a strip cut to the waist's girth plus a little ease (:data:`WAISTBAND_EASE`, which the patterns in
:mod:`tailor_warp.garments.designs` are cut with) and stiffened with interfacing. Three rules follow for a garment whose pattern is flattened again
from its 3D shape and draped on it:

- The band keeps its cut length. The placement and the fit leave it standing off the body, longer
  than cut; a pattern flattened at that length would loosen the band with every flatten until the
  garment slid onto the hips. :func:`band_drawn_in` gives the shape the panels are flattened from
  instead: the band drawn in to its cut length and the panels below it following over
  :data:`BAND_REACH` (their tops narrow and their sides tilt, so the hem keeps its length).
- A band worn over another garment (a top tucked in) is cut to pass round it: its length is at least
  the girth of the garments inside it at its height plus the same ease (:func:`band_lengths`).
- The band does not stretch like the garment's fabric: its triangles (those within
  :data:`BAND_WIDTH` of the top edge, :func:`interfaced_faces`) are at least as stiff as
  :data:`INTERFACING_STRETCH`, so a light fabric's band does not stretch over the hips under a
  skirt's weight.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull

from tailor_warp.mesh import pattern_edge_lengths, points_in_polygon
from tailor_warp.types import Garment

BAND_OPENINGS = ("waist",)  # boundary labels finished with a waistband
# a waistband is cut this much over the body's girth where it sits (a finger slides under it): the
# body widens below it, so the band holds the garment up; a looser one slides down to the hips
WAISTBAND_EASE = 0.02
BAND_REACH = 0.10  # m along the garment: how far below a band drawn in the panels narrow with it
BAND_WIDTH = 0.03  # m, a waistband's width: the strip below the top edge that is interfaced
# N/m, the least tensile stiffness of an interfaced band: a woven fusible interfacing on the fabric,
# as stiff as denim (tailor_warp.sim.fabrics)
INTERFACING_STRETCH = 2.0e4


def band_loops(garment: Garment) -> list[np.ndarray]:
    """The vertex loops of the garment's waistbands (none for a garment without one)."""
    return [np.asarray(loop, dtype=np.int64) for label in BAND_OPENINGS for loop in garment.boundaries.get(label, [])]


def _distance_from(garment: Garment, loop: np.ndarray, limit: float) -> np.ndarray:
    """Per vertex (V,), the distance along the mesh's edges to ``loop`` (inf beyond ``limit``)."""
    v = np.asarray(garment.vertices, dtype=np.float64)
    edges = np.asarray(garment.faces, dtype=np.int64)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    graph = sp.coo_matrix((np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1), (edges[:, 0], edges[:, 1])), shape=(len(v), len(v)))
    return dijkstra(graph.tocsr(), directed=False, indices=loop, min_only=True, limit=limit)


def _lengths_in(garment: Garment, pattern: np.ndarray) -> dict[tuple[int, int], float]:
    """Per 3D edge (smaller vertex first), its length in ``pattern``."""
    edges, lengths = pattern_edge_lengths(np.asarray(garment.faces), np.asarray(garment.uv_faces), pattern)
    return dict(zip(map(tuple, np.sort(edges, axis=1).tolist()), lengths.tolist()))


def band_lengths(garment: Garment, cut: np.ndarray, under: list[np.ndarray] = ()) -> dict[tuple[int, int], float]:
    """Per waistband edge (its 3D vertices, smaller first), the length it is held at: its length in the
    pattern ``cut`` (T, 2), scaled up where the band's loop must pass round the points ``under``
    (other garments' vertices): to the girth of those of them inside the band within
    :data:`BAND_WIDTH` of its height (the perimeter of their convex hull, as a tape reads it), plus
    :data:`WAISTBAND_EASE`."""
    v = np.asarray(garment.vertices, dtype=np.float64)
    length_in_cut = _lengths_in(garment, np.asarray(cut, dtype=np.float64))
    inner = np.concatenate([np.asarray(u, dtype=np.float64).reshape(-1, 3) for u in under]) if len(under) else np.zeros((0, 3))
    out = {}
    for loop in band_loops(garment):
        nxt = np.roll(loop, -1)
        edges = list(zip(np.minimum(loop, nxt).tolist(), np.maximum(loop, nxt).tolist()))
        cut_length = sum(length_in_cut[e] for e in edges)
        height = v[loop, 1].mean()
        near = inner[np.abs(inner[:, 1] - height) < BAND_WIDTH][:, [0, 2]]
        inside = near[points_in_polygon(near, v[loop][:, [0, 2]])]
        girth = ConvexHull(inside).area if len(inside) >= 3 else 0.0  # a 2D hull's "area" is its perimeter
        scale = max(1.0, (girth + WAISTBAND_EASE) / cut_length) if girth > 0.0 else 1.0
        out.update({e: length_in_cut[e] * scale for e in edges})
    return out


def band_drawn_in(garment: Garment, lengths: dict[tuple[int, int], float]) -> np.ndarray:
    """The garment's vertices (V, 3) with each waistband drawn in (or let out) to the edge ``lengths``
    (:func:`band_lengths`), toward the axis of the band's plane, and the points within
    :data:`BAND_REACH` of it following: fully at the band, not at all at that distance."""
    v = np.asarray(garment.vertices, dtype=np.float64).copy()
    for loop in band_loops(garment):
        nxt = np.roll(loop, -1)
        held = sum(lengths[(min(a, b), max(a, b))] for a, b in zip(loop.tolist(), nxt.tolist()))
        ratio = held / np.linalg.norm(v[nxt] - v[loop], axis=1).sum()
        centre = v[loop].mean(axis=0)
        normal = np.linalg.svd(v[loop] - centre)[2][-1]
        share = np.clip(1.0 - _distance_from(garment, loop, BAND_REACH) / BAND_REACH, 0.0, 1.0)
        radial = (v - centre) - np.outer((v - centre) @ normal, normal)
        v -= ((1.0 - ratio) * share)[:, None] * radial
    return v


def interfaced_faces(garment: Garment) -> np.ndarray | None:
    """The triangles (F,) bool of the garment's waistbands: every corner within :data:`BAND_WIDTH`
    of the top edge. ``None`` for a garment without one."""
    loops = band_loops(garment)
    if not loops:
        return None
    near = np.zeros(len(garment.vertices), dtype=bool)
    for loop in loops:
        near |= _distance_from(garment, loop, BAND_WIDTH) <= BAND_WIDTH
    return near[np.asarray(garment.faces)].all(axis=1)


__all__ = ["BAND_OPENINGS", "BAND_REACH", "BAND_WIDTH", "INTERFACING_STRETCH", "WAISTBAND_EASE", "band_drawn_in", "band_lengths", "band_loops",
           "interfaced_faces"]
