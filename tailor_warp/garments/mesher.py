"""Uniform, well-shaped triangles inside a 2D outline (permissively licensed: numpy + Qhull).

The interior is filled with a hexagonal lattice at the target edge length ``h`` (equilateral
triangles wherever the outline is far away), lattice points closer than ``0.6 h`` to the outline
are dropped so no sliver forms against it, the points are Delaunay-triangulated with
``scipy.spatial.Delaunay`` (Qhull), triangles outside the outline are discarded, and interior
points get a few passes of Laplacian smoothing with re-triangulation, which evens out the band
next to the outline. The outline points themselves are kept exactly, so panels sewn together
share their seam vertices.
"""

from __future__ import annotations

import igl
import numpy as np
from scipy.spatial import Delaunay, cKDTree

from tailor_warp.errors import InvalidMeshError
from tailor_warp.mesh import points_in_polygon

BOUNDARY_CLEARANCE = 0.6  # x h: interior points closer to the outline than this are dropped
SMOOTHING_PASSES = 6


def _inside_chunked(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    out = np.zeros(len(points), dtype=bool)
    step = max(1, 2_000_000 // max(len(polygon), 1))
    for i in range(0, len(points), step):
        out[i : i + step] = points_in_polygon(points[i : i + step], polygon)
    return out


def _hex_lattice(lo: np.ndarray, hi: np.ndarray, h: float) -> np.ndarray:
    dy = h * np.sqrt(3.0) / 2.0
    rows = np.arange(lo[1], hi[1] + dy, dy)
    cols = np.arange(lo[0] - h, hi[0] + h, h)
    u = cols[None, :] + (np.arange(len(rows)) % 2)[:, None] * (h / 2.0)
    v = np.broadcast_to(rows[:, None], u.shape)
    return np.stack([u.ravel(), v.ravel()], axis=1)


def _delaunay_inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    faces = Delaunay(points).simplices.astype(np.int64)
    # only a triangle of three outline points can lie outside (across a concave stretch)
    m = len(polygon)
    suspect = np.flatnonzero((faces < m).all(axis=1))
    outside = suspect[~_inside_chunked(points[faces[suspect]].mean(axis=1), polygon)]
    faces = np.delete(faces, outside, axis=0)
    p = points[faces]  # counter-clockwise, like the outline
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    faces[cross < 0] = faces[cross < 0][:, [0, 2, 1]]
    # Qhull closes runs of collinear outline points with flat triangles: drop them
    area = np.abs(cross)
    return faces[area > 1e-3 * np.median(area)]


def _missing_outline_segments(faces: np.ndarray, m: int) -> np.ndarray:
    edges = igl.edges(faces)  # unique, smaller index first
    n = int(faces.max()) + 1 if len(faces) else m
    i = np.arange(m)
    outline = np.sort(np.stack([i, (i + 1) % m], axis=1), axis=1)
    return i[~np.isin(outline[:, 0] * n + outline[:, 1], edges[:, 0] * n + edges[:, 1])]


def _triangulate(points: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay triangles inside the outline (the first ``m`` points), every outline segment an edge.

    An outline segment is missing from a Delaunay triangulation only when some point lies inside
    its diametral circle; such interior points are dropped (without a constrained Delaunay they
    are the only thing in the way).
    """
    polygon = points[:m]
    for _ in range(8):
        faces = _delaunay_inside(points, polygon)
        missing = _missing_outline_segments(faces, m)
        if len(missing) == 0:
            break
        a, b = polygon[missing], polygon[(missing + 1) % m]
        tree = cKDTree(points[m:])
        hits = tree.query_ball_point(0.5 * (a + b), 0.52 * np.linalg.norm(b - a, axis=1) + 1e-12)
        drop = {m + j for hit in hits for j in hit}
        if not drop:
            break
        points = np.delete(points, sorted(drop), axis=0)
    return points, faces


def triangulate_outline(outline: np.ndarray, h: float, name: str = "panel") -> tuple[np.ndarray, np.ndarray]:
    """``(points, faces)`` filling the closed counter-clockwise ``outline`` (M, 2) at edge length ``h``.

    The first M points are the outline itself, unchanged and in order.
    """
    outline = np.asarray(outline, dtype=np.float64)
    fine = np.concatenate([np.linspace(a, b, 8, endpoint=False) for a, b in zip(outline, np.roll(outline, -1, axis=0))])
    lattice = _hex_lattice(outline.min(axis=0), outline.max(axis=0), h)
    lattice = lattice[_inside_chunked(lattice, outline)]
    if len(lattice):
        lattice = lattice[cKDTree(fine).query(lattice)[0] > BOUNDARY_CLEARANCE * h]
    points = np.concatenate([outline, lattice])
    m = len(outline)
    points, faces = _triangulate(points, m)
    for _ in range(SMOOTHING_PASSES):
        if len(points) == m:
            break
        adjacency = igl.adjacency_matrix(faces).astype(np.float64)
        adjacency.resize(len(points), len(points))  # lattice points in no triangle have no neighbours
        sums = adjacency @ points
        counts = np.asarray(adjacency.sum(axis=1)).ravel()
        moved = points.copy()
        interior = np.arange(m, len(points))
        ok = counts[interior] > 0
        moved[interior[ok]] = sums[interior[ok]] / counts[interior[ok], None]
        # a point smoothed out of a concave outline stays where it was (only points near the
        # outline can leave it)
        near = np.flatnonzero(cKDTree(fine).query(moved[m:])[0] < h)
        inside = np.ones(len(points) - m, dtype=bool)
        inside[near] = _inside_chunked(moved[m:][near], outline)
        points[m:][inside] = moved[m:][inside]
        points, faces = _triangulate(points, m)
    used = np.unique(faces)
    if len(used) != len(points):  # lattice points that ended up in no triangle
        keep = np.zeros(len(points), dtype=bool)
        keep[used] = True
        keep[:m] = True
        remap = np.cumsum(keep) - 1
        points, faces = points[keep], remap[faces]
    # every outline segment must be a mesh edge, or a seam would have nothing to sew to
    missing = _missing_outline_segments(faces, m)
    if len(missing):
        raise InvalidMeshError(
            f"panel {name!r}: {len(missing)} outline segments are not mesh edges (the outline is too "
            "sharp for the target edge length): expected a smoother outline or a smaller edge length"
        )
    return points, faces.astype(np.int32)
