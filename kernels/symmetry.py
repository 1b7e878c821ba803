"""Mirror symmetry across x = 0: symmetric Chamfer distance between samples and their mirror images.

With m(p) = (-x, y, z) and P the sample set, the symmetric Chamfer distance between P and m(P) is

    mean_i min_j |m(p_i) - p_j|^2 + mean_j min_i |p_j - m(p_i)|^2

and since m is an isometry and its own inverse, |p_j - m(p_i)| = |m(p_j) - p_i|: both terms are
the same sum, so we compute the first and double it. Nearest neighbours come from a uniform grid
of the points sorted by cell (O(N) expected, not O(N^2)); the distance is then differentiated with
the neighbour index fixed, in both endpoints (p_i through its mirror image, and p_j).
"""

from __future__ import annotations

import numpy as np
import warp as wp

# how many times the search radius may double: from one cell to 2^24, which spans the whole grid
# (at most MAX_CELLS cells) from any query not millions of cells off the box
MAX_DOUBLINGS = 24
# the grid's cell in mean point spacings: the mirror image of a point lands within about half a
# spacing of its neighbour, so most queries end in their first radius; 1.5 scanned 50,000 samples
# fastest of 0.5-3 on the CPU with Warp's HashGrid (benchmarks/README.md, "Measurements behind
# design choices"; not measured again for the sorted grid)
CELL_SPACINGS = 1.5
# cells of the grid at most (two int32 per cell): 16 MB, a box a 50,000-sample garment fills at 1.5 spacings
MAX_CELLS = 1 << 21


@wp.func
def _cell_of(p: wp.vec3, lo: wp.vec3, cell: float, dims: wp.vec3i) -> wp.vec3i:
    """The grid cell holding ``p``; a point outside the box goes to the nearest border cell."""
    r = (p - lo) / cell
    return wp.vec3i(wp.clamp(int(wp.floor(r[0])), 0, dims[0] - 1), wp.clamp(int(wp.floor(r[1])), 0, dims[1] - 1),
                    wp.clamp(int(wp.floor(r[2])), 0, dims[2] - 1))


@wp.kernel
def cell_keys(points: wp.array(dtype=wp.vec3), lo: wp.vec3, cell: float, dims: wp.vec3i,
              keys: wp.array(dtype=wp.int32), ids: wp.array(dtype=wp.int32)):
    i = wp.tid()
    c = _cell_of(points[i], lo, cell, dims)
    keys[i] = (c[2] * dims[1] + c[1]) * dims[0] + c[0]
    ids[i] = i


@wp.kernel
def cell_ranges(keys: wp.array(dtype=wp.int32), n: int, starts: wp.array(dtype=wp.int32), ends: wp.array(dtype=wp.int32)):
    """Each occupied cell's slice [start, end) of the points sorted by cell (empty cells stay 0, 0)."""
    i = wp.tid()
    k = keys[i]
    # the neighbours' indices clamped: the Warp versions pyproject allows (from 1.10) did not short-circuit `or`
    before, after = keys[wp.max(i - 1, 0)], keys[wp.min(i + 1, n - 1)]
    if i == 0 or before != k:
        starts[k] = i
    if i == n - 1 or after != k:
        ends[k] = i + 1


@wp.kernel
def mirror_neighbours(
    points: wp.array(dtype=wp.vec3),
    ids: wp.array(dtype=wp.int32),
    starts: wp.array(dtype=wp.int32),
    ends: wp.array(dtype=wp.int32),
    lo: wp.vec3,
    cell: float,
    dims: wp.vec3i,
    neighbours: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    p = points[i]
    q = wp.vec3(-p[0], p[1], p[2])
    radius = cell
    best = int(-1)
    best_d2 = float(1.0e30)
    # The cells overlapping the cube of half-side `radius` around q hold every point within
    # `radius` of it (clamping keeps the order of cells), so a best candidate within `radius` is
    # the true nearest, and so is the best of a cube that covers the whole grid. Otherwise widen.
    for _step in range(MAX_DOUBLINGS):
        a = _cell_of(q - wp.vec3(radius), lo, cell, dims)
        b = _cell_of(q + wp.vec3(radius), lo, cell, dims)
        for z in range(a[2], b[2] + 1):
            for y in range(a[1], b[1] + 1):
                for x in range(a[0], b[0] + 1):
                    c = (z * dims[1] + y) * dims[0] + x
                    for k in range(starts[c], ends[c]):
                        j = ids[k]
                        r = points[j] - q
                        d2 = wp.dot(r, r)
                        if d2 < best_d2 or (d2 == best_d2 and j < best):
                            best_d2 = d2
                            best = j
        covered = a[0] == 0 and a[1] == 0 and a[2] == 0 and b[0] == dims[0] - 1 and b[1] == dims[1] - 1 and b[2] == dims[2] - 1
        if best >= 0 and (best_d2 <= radius * radius or covered):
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


class MirrorGrid:
    """A uniform grid of the points by cell over a fixed box, rebuilt in place by every
    :func:`nearest_mirror_neighbours` call.

    Its buffers stay allocated while the point count and the cells stay the same, and nothing in a
    rebuild reads host memory, so a CUDA graph may hold any number of these (Warp's ``HashGrid``
    copies its descriptor from one static host variable per rebuild, so two hash grids rebuilt in
    one graph both replay with the last one's descriptor).
    """

    def __init__(self, device) -> None:
        self.device = device
        self.shape: tuple[int, int, int, int] | None = None  # points, cells along x, y, z
        self.keys = self.ids = self.starts = self.ends = None

    def build(self, points: wp.array, lo: np.ndarray, cell: float, dims: tuple[int, int, int]) -> None:
        """Sort ``points`` by cell of the box from ``lo`` with ``dims`` cells of side ``cell``."""
        n = points.shape[0]
        if self.shape != (n, *dims):
            self.keys = wp.empty(2 * n, dtype=wp.int32, device=self.device)  # radix_sort_pairs works in twice the length
            self.ids = wp.empty(2 * n, dtype=wp.int32, device=self.device)
            self.starts = wp.empty(int(np.prod(dims)), dtype=wp.int32, device=self.device)
            self.ends = wp.empty(int(np.prod(dims)), dtype=wp.int32, device=self.device)
            self.shape = (n, *dims)
        wp.launch(cell_keys, n, inputs=[points, wp.vec3(*lo), cell, wp.vec3i(*dims)], outputs=[self.keys, self.ids], device=self.device)
        wp.utils.radix_sort_pairs(self.keys, self.ids, n)
        self.starts.zero_()
        self.ends.zero_()
        wp.launch(cell_ranges, n, inputs=[self.keys, n], outputs=[self.starts, self.ends], device=self.device)


def mirror_grid(device) -> MirrorGrid:
    """A grid for :func:`nearest_mirror_neighbours`, to make once and rebuild every call."""
    return MirrorGrid(device)


def nearest_mirror_neighbours(points: wp.array, bounds: np.ndarray, grid: MirrorGrid | None = None,
                              out: wp.array | None = None, area: float | None = None) -> wp.array:
    """For each Warp point (vec3), the index of the sample nearest to its mirror image (the lowest
    index among equally near ones).

    ``bounds`` is the (2, 3) bounding box of the points and their mirror images. The grid cell is
    ``CELL_SPACINGS`` times the mean point spacing on a surface of ``area`` (the surface the points
    lie on); without it, the mean spacing on the box's own surface, which overestimates an open
    garment's several times and makes every query scan more candidates. Any cell gives the exact
    neighbour; the cell grows where the box would need more than ``MAX_CELLS``. ``grid`` (from
    :func:`mirror_grid`) and ``out`` (int32, one per point) let a caller keep every buffer: a CUDA
    graph replays into the buffers it was captured with.
    """
    n = points.shape[0]
    lo, hi = bounds
    extent = np.maximum(hi - lo, 1e-9)
    if area is None:
        area = 2.0 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[2] * extent[0]) / CELL_SPACINGS**2
    cell = float(max(CELL_SPACINGS * np.sqrt(area / max(n, 1)), 1e-6))
    cells = np.maximum(np.ceil(extent / cell), 1.0)
    while cells.prod() > MAX_CELLS:  # a float product: no overflow
        cell *= 1.25
        cells = np.maximum(np.ceil(extent / cell), 1.0)
    dims = tuple(int(d) for d in cells)
    grid = grid or mirror_grid(points.device)
    grid.build(points, lo, cell, dims)
    neighbours = out if out is not None else wp.empty(n, dtype=wp.int32, device=points.device)
    wp.launch(
        mirror_neighbours, n,
        inputs=[points, grid.ids, grid.starts, grid.ends, wp.vec3(*lo), cell, wp.vec3i(*dims)],
        outputs=[neighbours], device=points.device,
    )
    return neighbours
