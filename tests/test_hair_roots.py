"""Poisson-disk roots against code of their own: sequential dart throwing with scipy's KD-tree."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import warp as wp
from scipy.spatial import cKDTree

from tailor_warp.hair.roots import _maximal_disk_set, poisson_disk_roots

DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])


def dart_throwing(points: np.ndarray, radius: float, rank: np.ndarray) -> list[int]:
    """Candidates taken one by one in rank order, each kept unless a kept one lies within ``radius``."""
    tree = cKDTree(points)
    blocked = np.zeros(len(points), dtype=bool)
    kept = []
    for i in np.argsort(rank):
        if not blocked[i]:
            kept.append(int(i))
            blocked[tree.query_ball_point(points[i], radius)] = True
    return kept


@pytest.mark.parametrize("device", DEVICES)
def test_disk_set_is_dart_throwing_in_rank_order(device):
    points = np.random.default_rng(0).random((4000, 3)) * [0.1, 0.1, 0.01]
    radius = 0.004
    chosen = _maximal_disk_set(points, radius, np.random.default_rng(7), device)
    rank = np.random.default_rng(7).permutation(len(points))  # the ranks _maximal_disk_set draws
    assert chosen.tolist() == dart_throwing(points, radius, rank)


def test_roots_are_blue_noise_on_the_scalp():
    from tailor_warp.body import build_body
    from tailor_warp.hair.regions import region_faces

    body = build_body()
    faces = region_faces(body, "scalp")
    roots = poisson_disk_roots(body.vertices, body.faces, faces, 3000, np.random.default_rng(1))
    assert len(roots.points) == 3000
    assert np.isin(roots.faces, faces).all()
    spacing, _ = cKDTree(roots.points).query(roots.points, k=2)
    nearest = spacing[:, 1]
    # a Poisson-disk set: no two roots much closer than the typical spacing, where as many points
    # drawn uniformly on the same triangles have pairs at a small fraction of it
    assert nearest.min() > 0.5 * np.median(nearest)
    scalp = trimesh.Trimesh(body.vertices, body.faces[faces], process=False)
    white, _ = trimesh.sample.sample_surface(scalp, 3000, seed=2)
    spacing, _ = cKDTree(white).query(white, k=2)
    assert spacing[:, 1].min() < 0.2 * np.median(spacing[:, 1])
