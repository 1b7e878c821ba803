"""Layered outfits: an outer garment kept outside the one beneath it.

Each garment is fitted against the body alone, so where a top and a bottom share a band of the
body (a t-shirt's hem over the trousers' waist) they interpenetrate. :func:`layered_pair` picks
which one goes outside (:func:`outer_over_inner`): the top worn untucked, or tucked in under the
bottom. The outer garment is moved out: every vertex closer than ``gap`` to the inner
garment's outer side is pushed along the inner surface's normal, and the push is smoothed over the
mesh so the hem moves as cloth would instead of in spikes. Vertices further than ``reach`` from
the inner garment are never moved, nor are those whose closest inner point lies on its border (a
t-shirt above the trousers' waistband is not inside the trousers, whatever the open edge's
normal says).
"""

from __future__ import annotations

import dataclasses

import igl
import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from tailor_warp.types import Garment

# 4 mm: two cotton layers' thickness plus air, and more than simcheck's 3 mm particle radius,
# so the drape starts without the layers in contact.
LAYER_GAP = 0.004
# 3 cm: a top this far from the bottom is not lying on it; leave it alone.
LAYER_REACH = 0.03


@dataclasses.dataclass(frozen=True)
class LayeringReport:
    """What layering changed: how many vertices moved and by how much at most (meters)."""

    outer: str
    inner: str
    moved_vertices: int
    max_push: float
    min_clearance: float  # smallest signed distance of the outer vertices in reach, after layering

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def outer_over_inner(outer: Garment, inner: Garment, gap: float = LAYER_GAP, reach: float = LAYER_REACH,
                     rounds: int = 6, device: str | None = None) -> tuple[Garment, LayeringReport]:
    """``outer`` moved so no vertex lies inside, or within ``gap`` of, ``inner``; and what moved.

    The inner garment's faces must face outward (ours do); its side is read from the closest
    point's pseudo-normal, which is what an open surface allows.
    """
    from tailor_warp.kernels import body_mesh, closest_points

    inner_mesh = body_mesh(inner.vertices, inner.faces, device=device, sign="normal")
    on_border = _border_test(inner.vertices, inner.faces)
    smooth = _neighbour_average(outer.faces, len(outer.vertices))
    start = np.asarray(outer.vertices, dtype=np.float64)
    offset = np.zeros_like(start)
    for _ in range(rounds):
        v = start + offset
        closest, distance = closest_points(v, inner_mesh)
        over = (np.abs(distance) < reach) & ~on_border(closest)
        push = np.where(over, np.clip(gap - distance, 0.0, None), 0.0)
        if not push.any():
            break
        towards = v - closest
        length = np.linalg.norm(towards, axis=1, keepdims=True)
        outward = np.sign(distance)[:, None] * towards / np.maximum(length, 1e-12)
        offset += push[:, None] * outward
        # Spread each push to the neighbours (never shrinking it), so the hem moves as one piece.
        for _ in range(4):
            spread = smooth @ offset
            offset = np.where((np.linalg.norm(spread, axis=1) > np.linalg.norm(offset, axis=1))[:, None], spread, offset)
    vertices = start + offset
    closest, after = closest_points(vertices, inner_mesh)
    in_reach = (np.abs(after) < reach) & ~on_border(closest)
    moved = np.linalg.norm(offset, axis=1)
    report = LayeringReport(
        outer=outer.name, inner=inner.name, moved_vertices=int((moved > 1e-6).sum()), max_push=float(moved.max(initial=0.0)),
        min_clearance=float(after[in_reach].min(initial=reach)),
    )
    return dataclasses.replace(outer, vertices=vertices), report


def layered_pair(top: Garment, bottom: Garment, device: str | None = None) -> tuple[Garment, Garment, LayeringReport]:
    """``top`` and ``bottom`` layered the way that moves the outer garment least, and what moved.

    Untucked (the top outside the bottom) or tucked in (the bottom outside the top), whichever
    needs the smaller largest push. A push is a displacement the fit never saw, and a long one
    shears the triangles beside it: a t-shirt's hem over jeans moves 4.2 cm untucked and
    the jeans' waist 6.7 cm tucked (min angle 18 -> 12.8 deg), while a tank top untucked over a
    circle skirt has to flare out 6.8 cm over the skirt (min angle 18 -> 4.9 deg) where the
    skirt's waistband moves 0.2 mm over the tucked tank.
    """
    untucked_top, untucked = outer_over_inner(top, bottom, device=device)
    tucked_bottom, tucked = outer_over_inner(bottom, top, device=device)
    if tucked.max_push < untucked.max_push:
        return top, tucked_bottom, tucked
    return untucked_top, bottom, untucked


def _border_test(vertices: np.ndarray, faces: np.ndarray):
    """A test of points on the surface: True where a point lies on the mesh's open border.

    A point on a border edge is within half that edge of one of its ends, so "nearer than 0.55 of
    the longest border edge to a border vertex" catches the border and nothing a row inside it.
    """
    border = igl.boundary_facets(np.asarray(faces, dtype=np.int64))[0]
    if len(border) == 0:
        return lambda points: np.zeros(len(points), dtype=bool)
    v = np.asarray(vertices, dtype=np.float64)
    reach = 0.55 * float(np.linalg.norm(v[border[:, 0]] - v[border[:, 1]], axis=1).max())
    tree = cKDTree(v[np.unique(border)])
    return lambda points: tree.query(points, distance_upper_bound=reach)[0] < reach


def _neighbour_average(faces: np.ndarray, count: int) -> sp.csr_matrix:
    """The (V, V) operator averaging each vertex's mesh neighbours."""
    adjacency = igl.adjacency_matrix(np.asarray(faces, dtype=np.int64)).astype(np.float64).tocsr()
    adjacency.resize(count, count)  # vertices after the last one a face uses have no neighbours
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    return sp.diags(1.0 / np.maximum(degree, 1.0)) @ adjacency
