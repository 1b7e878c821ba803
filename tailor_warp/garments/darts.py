"""Darts cut into a garment's pattern: slits whose two sides are sewn to each other.

A dart (:class:`~tailor_warp.garments.pattern.Dart`) is cut after the panels are meshed and sewn,
along the mesh edges nearest its line (the shortest path through the panel's triangles from its
start on the edge to its tip). Only the pattern is cut: every pattern point on the slit but the
tip gets a twin for the triangles on one side, both sewn into the same 3D vertex, so the 3D mesh
and everything built on it stay as they are, and the slit is a seam of the panel to itself that
a flatten of the garment's 3D shape opens into a wedge.
"""

from __future__ import annotations

import itertools

import igl
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from tailor_warp.errors import InvalidMeshError
from tailor_warp.garments.pattern import Pattern


def _slit(pattern_uv: np.ndarray, uv_faces: np.ndarray, piece_points: np.ndarray, start: np.ndarray, tip: np.ndarray) -> set[tuple[int, int]]:
    """The uv edges (smaller index first) of the path through the triangles ``uv_faces`` from the
    point of ``piece_points`` nearest ``start`` to the one nearest ``tip``."""
    edges = np.sort(uv_faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    length = np.linalg.norm(pattern_uv[edges[:, 0]] - pattern_uv[edges[:, 1]], axis=1)
    n = len(pattern_uv)
    graph = sp.coo_matrix((length, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    first = int(piece_points[np.argmin(np.linalg.norm(pattern_uv[piece_points] - start, axis=1))])
    last = int(piece_points[np.argmin(np.linalg.norm(pattern_uv[piece_points] - tip, axis=1))])
    _, before = dijkstra(graph, directed=False, indices=first, return_predecessors=True)
    path = [last]
    while path[-1] != first:
        if before[path[-1]] < 0:
            raise InvalidMeshError(f"a dart's tip at {tip.tolist()} cannot be reached from its start at {start.tolist()} inside its panel")
        path.append(int(before[path[-1]]))
    return {(min(a, b), max(a, b)) for a, b in itertools.pairwise(path)}


def cut_darts(pattern: Pattern, pieces: list[str], pattern_uv: np.ndarray, uv_faces: np.ndarray,
              piece_of_uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``pattern``'s darts cut into the sewn pattern (``pieces`` are the mirrored panels' names, as
    :func:`~tailor_warp.garments.stitch.stitch` makes them): the new pattern points, uv faces (in
    the same order) and piece of every point."""
    uv_faces = np.asarray(uv_faces, dtype=np.int64)
    if not pattern.darts:
        return pattern_uv, uv_faces, piece_of_uv
    cut_edges: set[tuple[int, int]] = set()
    for dart in pattern.darts:
        panel = pattern.panel(dart.panel)
        start, tip = dart.line(panel)
        # the right side is the left's mirror (u -> -u): its own piece, or the other half of a fold panel
        sides = [(f"{dart.panel}_left", 1.0), (f"{dart.panel}_right", -1.0)] if panel.fold is None else [(dart.panel, 1.0), (dart.panel, -1.0)]
        for piece, sign in sides:
            k = pieces.index(piece)
            faces = uv_faces[piece_of_uv[uv_faces[:, 0]] == k]
            cut_edges |= _slit(pattern_uv, faces, np.unique(faces), start * [sign, 1.0], tip * [sign, 1.0])
    n = len(pattern_uv)
    key = np.sort(uv_faces[:, [[0, 1], [1, 2], [2, 0]]], axis=2)  # (F, 3, 2): edge k of face f
    cuts = np.isin(key[..., 0] * n + key[..., 1], [a * n + b for a, b in cut_edges])
    points = np.column_stack([pattern_uv, np.zeros(len(pattern_uv))])
    new_points, new_faces, copy_of = igl.cut_mesh(points, uv_faces, cuts)
    return new_points[:, :2].copy(), new_faces, piece_of_uv[copy_of]


__all__ = ["cut_darts"]
