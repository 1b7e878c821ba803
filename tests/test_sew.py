"""Sewing a garment from its flat panels (tailor_warp.sim.sew, the Sewing option of drape).

Placement is checked with trimesh (distances to the body) and scipy (pairwise distances), not with
the libigl calls the placement uses; the Chamfer distance against a brute-force one.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial.distance import cdist, pdist

from tailor_warp.errors import InvalidParameterError
from tailor_warp.sim.drape import DrapeSettings
from tailor_warp.sim.sew import CLEARANCE_M, chamfer_mean, flat_panels, sew


@pytest.fixture(scope="module")
def coarse(default_tshirt):
    from tailor_warp.garments import build_garment

    body, _ = default_tshirt
    return body, build_garment("tshirt", body, edge_length=0.05)


def test_each_panel_lies_flat_as_its_pattern_and_clear_of_the_body(coarse):
    body, shirt = coarse
    panels = flat_panels(shirt, body)
    skin = trimesh.Trimesh(body.vertices, body.faces, process=False)
    for p in range(len(shirt.panels)):
        ids = np.unique(shirt.uv_faces[shirt.panel_of_face == p])
        placed, pattern = panels.points[ids], shirt.pattern_uv[ids]
        np.testing.assert_allclose(pdist(placed), pdist(pattern), atol=1e-9)  # a rigid copy of the pattern
        assert np.linalg.svd(placed - placed.mean(axis=0), compute_uv=False)[2] < 1e-9  # flat
    _, distance, _ = trimesh.proximity.closest_point(skin, panels.points)
    inside = skin.contains(panels.points)
    assert not inside.any() and distance.min() >= CLEARANCE_M - 1e-6
    # every copy of one garment vertex is in one group; vertices on no seam have no group
    groups = panels.groups()
    for g in np.unique(groups[groups >= 0])[:50]:
        assert len(np.unique(panels.vertex_of[groups == g])) == 1 and (groups == g).sum() >= 2
    assert (np.bincount(panels.vertex_of)[panels.vertex_of[groups < 0]] == 1).all()


def test_sewing_closes_the_seams_and_holds_them_under_gravity(coarse):
    body, shirt = coarse
    sewn = sew(body, shirt, DrapeSettings(frames=120), sewing_frames=40, pull=0.1)
    start, sewn_gap, end = sewn.seam_gap(0), sewn.seam_gap(40), sewn.seam_gap(-1)
    assert start > 0.1 and sewn_gap < start / 3 and end < 1e-4, (start, sewn_gap, end)
    skin = trimesh.Trimesh(body.vertices, body.faces, process=False)
    assert skin.contains(sewn.vertices).mean() < 0.01  # hanging on the body, not through it
    assert sewn.vertices.shape == shirt.vertices.shape


def test_a_garment_without_a_pattern_cannot_be_sewn(coarse):
    import dataclasses

    body, shirt = coarse
    with pytest.raises(InvalidParameterError, match="no sewing pattern"):
        flat_panels(dataclasses.replace(shirt, pattern_uv=None), body)


def test_chamfer_mean_is_the_mean_of_both_directions():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=(200, 3)), rng.normal(size=(150, 3)) + 0.3
    d = cdist(a, b)
    assert chamfer_mean(a, b) == pytest.approx(0.5 * (d.min(axis=1).mean() + d.min(axis=0).mean()), rel=1e-12)
