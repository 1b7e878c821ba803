"""Strand roots: Poisson-disk samples on a region of the body surface, from the spec's seed.

Candidates are drawn area-uniformly on the region's triangles; a maximal subset of them under the
disk radius (every kept pair at least ``r`` apart, every dropped candidate within ``r`` of a kept
one) is what dart throwing in a random order keeps. It is found in parallel rounds on the device
(``kernels.hair.disk_first_in_rank`` and ``disk_decide`` on a Warp hash grid), with ranks drawn
from the generator, so it is deterministic given the generator, unlike libigl's ``blue_noise``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

CANDIDATES_PER_ROOT = 4
# kept points per r^2 of area in a maximal Poisson-disk set (about 1 / (0.55 r^2), measured)
PACKING = 1.8
CHECK_EVERY = 4  # Luby rounds between reads of the undecided count


@dataclass
class Roots:
    """Root points on the body with the triangle each lies on and the smooth surface normal there."""

    points: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (N,) int64, body triangle indices
    normals: np.ndarray  # (N, 3) float64, unit


def poisson_disk_roots(vertices: np.ndarray, faces: np.ndarray, region: np.ndarray, count: int, rng: np.random.Generator,
                       keep: Callable[[np.ndarray], np.ndarray] | None = None, device: str = "cpu") -> Roots:
    """``count`` roots on the triangles ``region`` (indices into ``faces``), about evenly spaced.

    ``keep(points)`` gives each candidate's probability of being kept (a density map in [0, 1]);
    the disk radius is chosen for the count after that thinning.
    """
    import igl

    if count <= 0 or len(region) == 0:
        return Roots(np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros((0, 3)))
    corners = vertices[faces[region]]
    areas = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    total = float(areas.sum())
    n = CANDIDATES_PER_ROOT * count
    face_pick = rng.choice(len(region), size=n, p=areas / total)
    s, t = np.sqrt(rng.random(n)), rng.random(n)
    bary = np.stack([1.0 - s, s * (1.0 - t), s * t], axis=1)
    points = np.einsum("nk,nkd->nd", bary, corners[face_pick])
    weight = np.ones(n) if keep is None else np.clip(keep(points), 0.0, 1.0)
    kept_share = float(weight.mean())
    accept = rng.random(n) < weight
    points, face_pick, bary = points[accept], face_pick[accept], bary[accept]
    radius = np.sqrt(total * kept_share / (PACKING * count * 1.1))
    chosen = _maximal_disk_set(points, radius, rng, device)
    if len(chosen) < count:  # too sparse for the count: shrink the disk once
        radius *= np.sqrt(len(chosen) / (count * 1.15))
        chosen = _maximal_disk_set(points, radius, rng, device)
    chosen = chosen[:count]  # a random subset of a disk set is still a disk set
    if len(chosen) < count:
        rest = np.setdiff1d(np.arange(len(points)), chosen)
        chosen = np.concatenate([chosen, rest[: count - len(chosen)]])
    body_faces = region[face_pick[chosen]]
    normals = igl.per_vertex_normals(vertices, faces)
    normal = np.einsum("nk,nkd->nd", bary[chosen], normals[faces[body_faces]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return Roots(points[chosen], body_faces.astype(np.int64), normal)


def _maximal_disk_set(points: np.ndarray, radius: float, rng: np.random.Generator, device: str) -> np.ndarray:
    """Indices of a maximal subset of ``points`` no two closer than ``radius``, in random order."""
    import warp as wp

    from tailor_warp.kernels.hair import DISK_KEPT, disk_decide, disk_first_in_rank

    rank = rng.permutation(len(points))
    # candidates in grid-cell order, so the neighbours a thread reads lie together in memory (3x on the CPU)
    cell = np.floor(points / radius).astype(np.int64)
    order = np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))
    p = wp.array(points[order].astype(np.float32), dtype=wp.vec3, device=device)
    ranks = wp.array(rank[order].astype(np.int32), dtype=wp.int32, device=device)
    grid = wp.HashGrid(128, 128, 128, device=device)
    grid.build(p, float(radius))
    state = wp.zeros(len(points), dtype=wp.int32, device=device)
    first = wp.zeros(len(points), dtype=wp.int32, device=device)
    undecided = wp.zeros(1, dtype=wp.int32, device=device)
    done = False
    while not done:  # every round keeps at least the first-ranked undecided candidate
        for round_ in range(CHECK_EVERY):  # rounds past the end are no-ops; reading the count waits for the device
            if round_ == CHECK_EVERY - 1:  # the count read is the last round's
                undecided.zero_()
            wp.launch(disk_first_in_rank, len(points), inputs=[grid.id, p, ranks, float(radius), state], outputs=[first],
                      device=device)
            wp.launch(disk_decide, len(points), inputs=[grid.id, p, float(radius), first, state, undecided], device=device)
        done = int(undecided.numpy()[0]) == 0
    chosen = order[np.flatnonzero(state.numpy() == DISK_KEPT)]
    return chosen[np.argsort(rank[chosen])]
