"""Layering: a top kept outside the bottom it overlaps, checked against analytic cylinders."""

from __future__ import annotations

import numpy as np

from tailor_warp.layering import LAYER_GAP, layered_pair, outer_over_inner
from tailor_warp.types import Garment


def _tube(radius: float, y0: float, y1: float, name: str, segments: int = 96, rows: int = 41, flare: float = 0.0) -> Garment:
    """An open cylinder around the Y axis with outward-facing triangles; a cone widening by
    ``flare`` from the top ``y1`` down to ``y0`` if that is given."""
    theta = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ys = np.linspace(y0, y1, rows)
    t, y = np.meshgrid(theta, ys)
    r = radius + flare * (y1 - y) / (y1 - y0)
    vertices = np.stack([r * np.sin(t), y, r * np.cos(t)], axis=-1).reshape(-1, 3)
    idx = np.arange(rows * segments).reshape(rows, segments)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = idx[1:], np.roll(idx[1:], -1, axis=1)
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([b, d, c], -1).reshape(-1, 3)]).astype(np.int32)
    n = len(vertices)
    return Garment(name=name, template=name, category="upper", vertices=vertices, faces=faces,
                   uv=np.zeros((n, 2), np.float32), uv_faces=faces.copy(), panels=["all"],
                   panel_of_face=np.zeros(len(faces), np.int32), boundaries={}, mirror=-np.ones(n, np.int32),
                   skin_joints=np.zeros((n, 1), np.int32), skin_weights=np.ones((n, 1), np.float32))


def _radius(v: np.ndarray) -> np.ndarray:
    return np.hypot(v[:, 0], v[:, 2])


def test_faces_of_the_test_tube_point_outward():
    tube = _tube(0.1, 0.0, 1.0, "t")
    v, f = tube.vertices, tube.faces
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    centres = v[f].mean(axis=1)
    assert (np.einsum("ij,ij->i", normals[:, [0, 2]], centres[:, [0, 2]]) > 0).all()


def test_top_inside_the_bottom_is_moved_out_by_the_gap():
    inner = _tube(0.15, 0.60, 1.00, "trousers")
    outer = _tube(0.14, 0.90, 1.30, "tshirt")
    layered, report = outer_over_inner(outer, inner)
    # the row level with the trousers' rim counts as beside the border, not inside: skip it
    overlap = layered.vertices[:, 1] <= 1.0 - 0.01 + 1e-9
    chord_sag = 0.15 * (1 - np.cos(np.pi / 96))
    assert (_radius(layered.vertices[overlap]) >= 0.15 + LAYER_GAP - chord_sag - 2e-4).all()
    assert report.max_push >= 0.15 + LAYER_GAP - 0.14 - chord_sag - 2e-4
    assert report.min_clearance >= LAYER_GAP - chord_sag - 2e-4
    far = outer.vertices[:, 1] > 1.15
    np.testing.assert_allclose(layered.vertices[far], outer.vertices[far], atol=1e-4)
    np.testing.assert_array_equal(layered.faces, outer.faces)


def test_top_already_outside_is_left_alone():
    inner = _tube(0.15, 0.60, 1.00, "trousers")
    outer = _tube(0.17, 0.90, 1.30, "tshirt")
    layered, report = outer_over_inner(outer, inner)
    assert report.moved_vertices == 0
    np.testing.assert_array_equal(layered.vertices, outer.vertices)


def test_a_top_over_a_flared_skirt_is_tucked_in():
    # the skirt flares from 15 cm at the waist (y = 1) to 40 cm at the hem: worn untucked, the
    # top's lower 20 cm would have to flare out by up to 9 cm; tucked, the waistband moves 1.4 cm
    skirt = _tube(0.15, 0.50, 1.00, "skirt_circle", flare=0.25)
    top = _tube(0.16, 0.80, 1.30, "tanktop")
    _, untucked = outer_over_inner(top, skirt)
    layered_top, layered_skirt, report = layered_pair(top, skirt)
    assert (report.outer, report.inner) == ("skirt_circle", "tanktop")
    assert report.max_push < untucked.max_push
    np.testing.assert_array_equal(layered_top.vertices, top.vertices)
    waist = layered_skirt.vertices[:, 1] > 0.82  # the band around the top, less the rows beside its hem
    assert (_radius(layered_skirt.vertices[waist]) >= 0.16 + LAYER_GAP - 0.16 * (1 - np.cos(np.pi / 96)) - 2e-4).all()


def test_a_top_already_over_the_trousers_stays_untucked():
    trousers = _tube(0.15, 0.60, 1.00, "trousers")
    top = _tube(0.17, 0.90, 1.30, "tshirt")
    _, layered_trousers, report = layered_pair(top, trousers)
    assert (report.outer, report.inner, report.moved_vertices) == ("tshirt", "trousers", 0)
    np.testing.assert_array_equal(layered_trousers.vertices, trousers.vertices)
