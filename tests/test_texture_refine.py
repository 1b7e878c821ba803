"""Refinement of a baked texture on a tube sewn from two panels: holes filled from their own chart
only, seam sides brought to agreement, the 2x upsampling. Values are checked against the input's
own construction (constant charts, a colour per 3D point)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import binary_erosion

from tailor_warp.texture import texel_map
from tailor_warp.texture.refine import refine
from tailor_warp.texture.render import garment_surface

SEGMENTS, RINGS, RADIUS, HEIGHT = 32, 12, 0.2, 0.5
SIZE = 128


def _two_panel_tube():
    """A tube of two half-cylinder panels (front: x >= 0 side angles 0..pi, back: pi..2 pi), each its own UV chart."""
    vertices, faces, uv, uv_faces, chart = [], [], [], [], []
    angle = np.linspace(0.0, 2.0 * np.pi, 2 * SEGMENTS + 1)[:-1]
    heights = np.linspace(0.0, HEIGHT, RINGS + 1)
    for a in angle:
        for y in heights:
            vertices.append((RADIUS * np.sin(a), y, RADIUS * np.cos(a)))
    index = np.arange(len(vertices)).reshape(2 * SEGMENTS, RINGS + 1)
    for panel in range(2):
        columns = [(panel * SEGMENTS + k) % (2 * SEGMENTS) for k in range(SEGMENTS + 1)]
        base = len(uv)
        for k in range(SEGMENTS + 1):
            for j in range(RINGS + 1):
                uv.append((0.05 + 0.45 * panel + 0.4 * k / SEGMENTS, 0.1 + 0.8 * j / RINGS))
        local = base + np.arange((SEGMENTS + 1) * (RINGS + 1)).reshape(SEGMENTS + 1, RINGS + 1)
        for k in range(SEGMENTS):
            for j in range(RINGS):
                a, b = index[columns[k], j], index[columns[k + 1], j]
                c, d = index[columns[k + 1], j + 1], index[columns[k], j + 1]
                ta, tb, tc, td = local[k, j], local[k + 1, j], local[k + 1, j + 1], local[k, j + 1]
                faces += [(a, b, c), (a, c, d)]
                uv_faces += [(ta, tb, tc), (ta, tc, td)]
                chart += [panel, panel]
    return (np.array(vertices), np.array(faces), np.array(uv, dtype=np.float32), np.array(uv_faces), np.array(chart))


def tube_garment():
    """The two-panel tube as a :class:`~tailor_warp.types.Garment` (no pattern, no mirror map), for the stage."""
    from tailor_warp.types import Garment

    vertices, faces, uv, uv_faces, _ = _two_panel_tube()
    return Garment("tube", "tube", "upper", vertices, faces.astype(np.int32), uv, uv_faces.astype(np.int32), ["a", "b"],
                   np.zeros(len(faces), np.int32), {}, -np.ones(len(vertices), np.int32),
                   np.zeros((len(vertices), 1), np.int32), np.ones((len(vertices), 1), np.float32))


@pytest.fixture(scope="module")
def tube():
    vertices, faces, uv, uv_faces, chart = _two_panel_tube()
    surface = garment_surface(vertices, faces, uv, uv_faces)
    return surface, texel_map(surface, SIZE), chart


def test_holes_fill_from_their_own_chart_only(tube):
    surface, texels, chart = tube
    face = texels.face
    chart_of_texel = np.where(face >= 0, chart[np.maximum(face, 0)], -1)
    texture = np.where((chart_of_texel == 1)[..., None], 1.0, 0.0).astype(np.float32) * np.ones(3, dtype=np.float32)
    weight = (face >= 0).astype(np.float32)
    rows, cols = np.nonzero(chart_of_texel == 1)
    hole = (chart_of_texel == 1) & (np.abs(np.arange(SIZE)[None, :] - cols.mean()) < 12) & (np.abs(np.arange(SIZE)[:, None] - rows.mean()) < 20)
    weight[hole] = 0.0
    texture[hole] = 0.5  # what a bake leaves there is not read
    result = refine(texture, weight, surface, texels)
    assert result.coverage == 1.0 and result.seen == pytest.approx(1.0 - hole.sum() / (face >= 0).sum())
    np.testing.assert_allclose(result.texture[hole], 1.0, atol=1e-5)  # the back panel's colour, none of the front's 0
    # away from the seams (where both sides meet halfway) the front keeps its 0
    front_inside = binary_erosion(chart_of_texel == 0, iterations=2)
    np.testing.assert_allclose(result.texture[front_inside], 0.0, atol=1e-5)


def test_both_sides_of_a_seam_agree_after_refinement(tube):
    surface, texels, chart = tube
    # each side's texels hold a colour of their own 3D point plus a per-panel offset: a seam step of 0.3
    position = np.zeros((SIZE * SIZE, 3))
    position[texels.texels] = texels.position
    offset = np.zeros(SIZE * SIZE)
    offset[texels.texels] = 0.3 * chart[texels.face.ravel()[texels.texels]]
    texture = (0.3 + 0.3 * np.sin(5.0 * position) + offset[:, None]).reshape(SIZE, SIZE, 3).astype(np.float32)
    weight = (texels.face >= 0).astype(np.float32)
    before = _seam_step(texture, surface)
    after = _seam_step(refine(texture, weight, surface, texels).texture, surface)
    assert before > 0.25 and after < 0.02, (before, after)


def _seam_step(texture: np.ndarray, surface) -> float:
    """Mean difference between the texels right at both sides of the two seams (the chart's last texel
    column inside each edge), at matching heights."""
    inside_right = lambda s: int(np.floor(s * SIZE - 0.5))  # the last texel centre left of the edge s
    inside_left = lambda s: int(np.ceil(s * SIZE - 0.5))  # the first texel centre right of it
    steps = []
    for j in range(1, RINGS):
        row = int((1.0 - (0.1 + 0.8 * j / RINGS)) * SIZE)
        for ca, cb in ((inside_right(0.45), inside_left(0.5)), (inside_right(0.9), inside_left(0.05))):
            steps.append(np.abs(texture[row, ca] - texture[row, cb]).mean())
    return float(np.mean(steps))


def test_upsampling_doubles_the_side_and_keeps_a_constant_chart(tube):
    surface, texels, _ = tube
    texture = np.full((SIZE, SIZE, 3), 0.4, dtype=np.float32)
    result = refine(texture, (texels.face >= 0).astype(np.float32), surface, texels, upsample=True)
    assert result.texture.shape == (2 * SIZE, 2 * SIZE, 3)
    np.testing.assert_allclose(result.texture, 0.4, atol=1e-4)
