"""The ARAP flattening against libigl's own (igl.arap_solve with dim=2), the independent implementation."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import trimesh

from tailor_warp.arap import arap_uv


def _libigl(points, faces, fixed, fixed_uv, start, iterations):
    data = igl.ARAPData()
    data.max_iter = iterations
    igl.arap_precomputation(points, faces, 2, fixed.astype(np.int32), data)
    return igl.arap_solve(np.ascontiguousarray(fixed_uv, dtype=np.float64), data, np.ascontiguousarray(start, dtype=np.float64))


@pytest.fixture(scope="module")
def cap():
    """A doubly curved patch (no isometric flattening exists) with an irregular triangulation."""
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.3)
    keep = sphere.vertices[sphere.faces].mean(axis=1)[:, 2] > 0.12
    patch = trimesh.Trimesh(sphere.vertices, sphere.faces[keep], process=False)
    patch.remove_unreferenced_vertices()
    rng = np.random.default_rng(3)
    points = patch.vertices + rng.normal(scale=0.002, size=patch.vertices.shape)
    start = points[:, :2] * 1.05  # a projection, a little too large: the sweeps have work to do
    return points, np.asarray(patch.faces, dtype=np.int64), start


@pytest.mark.parametrize("iterations", [1, 7, 60])
def test_one_pinned_point_matches_libigl(cap, iterations):
    points, faces, start = cap
    fixed = np.array([0])
    ours = arap_uv(points, faces, fixed, start[fixed], start, iterations)
    theirs = _libigl(points, faces, fixed, start[fixed], start, iterations)
    moved = np.abs(theirs - start).max()
    assert moved > 1e-3  # the comparison is not of two copies of the start
    np.testing.assert_allclose(ours, theirs, atol=1e-10 * moved + 1e-12)


def test_a_pinned_outline_matches_libigl_and_stays_put(cap):
    points, faces, start = cap
    outline = igl.boundary_loop(faces)
    fixed_uv = start[outline] * 0.97
    ours = arap_uv(points, faces, outline, fixed_uv, start, 20)
    np.testing.assert_array_equal(ours[outline], fixed_uv)
    np.testing.assert_allclose(ours, _libigl(points, faces, outline, fixed_uv, start, 20), atol=1e-12)


def test_a_flat_mesh_is_laid_out_rigidly():
    """A plane triangulation has an isometric flattening, its own shape: the layout reaches it up
    to a rotation about the pinned point, from a start that is not."""
    from scipy.spatial import Delaunay

    xs, ys = np.meshgrid(np.linspace(0.0, 0.2, 9), np.linspace(0.0, 0.1, 5))
    uv = np.stack([xs.ravel(), ys.ravel()], axis=1)
    faces = Delaunay(uv).simplices.astype(np.int64)
    points = np.column_stack([uv, np.zeros(len(uv))]) @ trimesh.transformations.rotation_matrix(0.7, [1, 2, 3])[:3, :3].T
    start = uv + 0.004 * np.sin(40 * uv[:, ::-1])
    out = arap_uv(points, faces, np.array([4]), uv[[4]], start, 300)
    u, _, vt = np.linalg.svd((out - out.mean(0)).T @ (uv - uv.mean(0)))
    aligned = (out - out.mean(0)) @ (u @ vt) + uv.mean(0)
    assert np.abs(start - uv).max() > 3e-3 and np.abs(aligned - uv).max() < 1e-8


def test_a_piece_without_a_pinned_point_is_refused(cap):
    points, faces, start = cap
    shifted = faces + len(points)
    two = np.concatenate([points, points + 1.0]), np.concatenate([faces, shifted])
    with pytest.raises(ValueError, match="fixed point in every connected piece: 2 pieces, 1 with one"):
        arap_uv(*two, np.array([0]), start[[0]], np.concatenate([start, start]), 5)
