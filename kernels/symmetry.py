"""Mirror symmetry across x = 0: symmetric Chamfer distance between samples and their mirror images.

With m(p) = (-x, y, z) and P the sample set, the symmetric Chamfer distance between P and m(P) is

    mean_i min_j |m(p_i) - p_j|^2 + mean_j min_i |p_j - m(p_i)|^2

and since m is an isometry and its own inverse, |p_j - m(p_i)| = |m(p_j) - p_i|: both terms are
the same sum, so we compute the first and double it. Nearest neighbours come from Warp's hash
grid (O(N) expected, not O(N^2)); the distance is then differentiated with the neighbour index
fixed, in both endpoints (p_i through its mirror image, and p_j).
"""

from __future__ import annotations

import numpy as np
import warp as wp

# how many times the search radius may double before the whole bounding box is covered
MAX_DOUBLINGS = 24
# the hash grid's cell in mean point spacings: the mirror image of a point lands within about half a
# spacing of its neighbour, so most queries end in their first radius; 1.5 scanned 50,000 samples
# fastest of 0.5-3 on the CPU (benchmarks/README.md, "Measurements behind design choices")
CELL_SPACINGS = 1.5


@wp.kernel
def mirror_neighbours(
    grid: wp.uint64,
    points: wp.array(dtype=wp.vec3),
    cell: float,
    diagonal: float,
    neighbours: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    p = points[i]
    q = wp.vec3(-p[0], p[1], p[2])
    radius = cell
    best = int(-1)
    best_d2 = float(1.0e30)
    # The grid enumerates every point within `radius` (and some beyond); a best candidate within
    # `radius` is therefore the true nearest. Otherwise widen the search, up to the bounding box.
    for _step in range(MAX_DOUBLINGS):
        query = wp.hash_grid_query(grid, q, radius)
        j = int(0)
        while wp.hash_grid_query_next(query, j):
            r = points[j] - q
            d2 = wp.dot(r, r)
            if d2 < best_d2:
                best_d2 = d2
                best = j
        if best >= 0 and (best_d2 <= radius * radius or radius > diagonal):
            break
        radius = radius * 2.0
    neighbours[i] = best


@wp.kernel
def chamfer_loss_kernel(
    points: wp.array(dtype=wp.vec3),
    neighbours: wp.array(dtype=wp.int32),
    scale: float,
    loss: wp.array(dtype=wp.float32),
):
    i = wp.tid()
    p = points[i]
    r = points[neighbours[i]] - wp.vec3(-p[0], p[1], p[2])
    wp.atomic_add(loss, 0, wp.dot(r, r) * scale)


def mirror_grid(device) -> wp.HashGrid:
    """A hash grid for :func:`nearest_mirror_neighbours`, to build once and rebuild every call."""
    return wp.HashGrid(128, 128, 128, device=device)


def nearest_mirror_neighbours(points: wp.array, bounds: np.ndarray, grid: wp.HashGrid | None = None,
                              out: wp.array | None = None, area: float | None = None) -> wp.array:
    """For each Warp point (vec3), the index of the sample nearest to its mirror image.

    ``bounds`` is the (2, 3) bounding box of the points and their mirror images. The grid cell is
    ``CELL_SPACINGS`` times the mean point spacing on a surface of ``area`` (the surface the points
    lie on); without it, the mean spacing on the box's own surface, which overestimates an open
    garment's several times and makes every query scan more candidates. Any cell gives the exact
    neighbour. ``grid`` (from :func:`mirror_grid`) and ``out`` (int32, one per point) let a caller
    keep every buffer: a CUDA graph replays into the buffers it was captured with.
    """
    n = points.shape[0]
    lo, hi = bounds
    extent = np.maximum(hi - lo, 1e-9)
    if area is None:
        area = 2.0 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[2] * extent[0]) / CELL_SPACINGS**2
    cell = float(max(CELL_SPACINGS * np.sqrt(area / max(n, 1)), 1e-6))
    grid = grid or mirror_grid(points.device)
    grid.build(points, cell)
    neighbours = out if out is not None else wp.empty(n, dtype=wp.int32, device=points.device)
    wp.launch(
        mirror_neighbours, n, inputs=[grid.id, points, cell, float(np.linalg.norm(extent))], outputs=[neighbours], device=points.device
    )
    return neighbours
