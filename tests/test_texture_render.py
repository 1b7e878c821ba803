"""The texture renderer and bake against independent references: libigl's ray caster, the analytic
geometry of a cylinder, and the paper's weighting computed here by hand; on the CPU and, where
Warp sees one, on cuda:0 (the renders and the bake then stay on the GPU)."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import trimesh
import warp as wp

from tailor_warp.errors import InvalidParameterError
from tailor_warp.texture import bake, equator_cameras, render_views, reproject, texel_map, view_weights

RADIUS, HEIGHT, SEGMENTS, RINGS = 0.2, 0.6, 96, 24
DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])


def _cylinder():
    """An open cylinder around Y with its side unrolled into UV (one seam at angle 0, where u wraps)."""
    angle = np.linspace(0.0, 2.0 * np.pi, SEGMENTS + 1)
    heights = np.linspace(0.0, HEIGHT, RINGS + 1)
    a, y = np.meshgrid(angle, heights)
    uv_scale = 0.9 / (2.0 * np.pi * RADIUS)  # texture units per meter; 0.05 margins
    uv = np.column_stack([0.05 + (a * RADIUS * uv_scale).ravel(), 0.05 + (y * uv_scale).ravel()])
    ring = SEGMENTS + 1
    ids = np.arange(ring * (RINGS + 1)).reshape(RINGS + 1, ring)
    quads = np.stack([ids[:-1, :-1], ids[:-1, 1:], ids[1:, 1:], ids[1:, :-1]], axis=-1).reshape(-1, 4)
    uv_faces = np.concatenate([quads[:, [0, 2, 1]], quads[:, [0, 3, 2]]])
    # positions: the last column of every ring is the first one again (welded in 3D, not in UV)
    weld = ids.copy()
    weld[:, -1] = weld[:, 0]
    welded = weld.ravel()
    _, vertex_of, inverse = np.unique(welded, return_index=True, return_inverse=True)
    positions = np.column_stack([RADIUS * np.sin(a).ravel(), y.ravel(), RADIUS * np.cos(a).ravel()])[vertex_of]
    faces = inverse[uv_faces]
    return positions, faces, uv, uv_faces


def _smooth_texture(size: int) -> np.ndarray:
    y, x = (np.mgrid[0:size, 0:size] + 0.5) / size
    return np.stack([0.5 + 0.4 * np.sin(6 * x), 0.5 + 0.4 * np.cos(5 * y), 0.5 + 0.3 * np.sin(4 * (x + y))], -1)


@pytest.fixture(scope="module", params=DEVICES)
def cylinder_views(request):
    vertices, faces, uv, uv_faces = _cylinder()
    band = trimesh.creation.box(extents=(0.6, 0.1, 0.6))
    band.apply_translation((0.0, 0.3, 0.0))  # hides the heights 0.25..0.35 from every equator view
    cameras = equator_cameras(vertices.min(axis=0), vertices.max(axis=0), count=6, resolution=160)
    renders = render_views(vertices, faces, uv, uv_faces, cameras, occluders=[(band.vertices, band.faces)],
                           device=request.param)
    return (vertices, faces, uv, uv_faces), band, renders


def test_orthographic_views_match_libigl_ray_casts(cylinder_views):
    (vertices, faces, _, _), band, renders = cylinder_views
    all_vertices = np.concatenate([vertices, band.vertices])
    all_faces = np.concatenate([faces, np.asarray(band.faces) + len(vertices)]).astype(np.int64)
    for render in renders[:2]:
        camera = render.camera
        size = camera.pixel_size()
        for row in range(1, camera.height, 6):
            for col in range(2, camera.width, 6):
                offset = (col + 0.5 - camera.width / 2) * size * camera.right + (camera.height / 2 - row - 0.5) * size * camera.up
                origin = camera.position + offset
                hits = igl.ray_mesh_intersect(origin, camera.direction.astype(np.float64), all_vertices, all_faces, True)
                on_garment = bool(hits) and hits[0][0] < len(faces)
                if on_garment != bool(render.mask[row, col]):
                    # only a ray through a triangle's edge may go either way
                    assert hits and min(hits[0][2], hits[0][3], 1 - hits[0][2] - hits[0][3]) < 1e-3
                    continue
                if on_garment:
                    assert render.face[row, col] == hits[0][0]
                    assert abs(render.depth[row, col] - hits[0][1]) < 1e-4


def test_perspective_hits_lie_on_their_pixel_rays(cylinder_views):
    (vertices, faces, uv, uv_faces), _, renders = cylinder_views
    camera = equator_cameras(vertices.min(axis=0), vertices.max(axis=0), count=4, resolution=96, perspective=True)[1]
    render = render_views(vertices, faces, uv, uv_faces, [camera], device=renders[0].device)[0]
    points = render.position[render.mask].astype(np.float64)
    # on the cylinder's surface ...
    np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 2]), RADIUS, atol=2e-3)
    # ... on the pixel's own ray: the projection lands on the pixel centre, at the stored depth
    col, row, depth = camera.project(points)
    rows, cols = np.nonzero(render.mask)
    np.testing.assert_allclose(col, cols, atol=1e-3)
    np.testing.assert_allclose(row, rows, atol=1e-3)
    np.testing.assert_allclose(depth, render.depth[render.mask], rtol=1e-4)
    # a perspective view of a convex-ish tube from the side sees less than half of its circumference
    angles = np.arctan2(points[:, 0], points[:, 2])
    assert np.ptp(angles) < np.pi


def test_equator_views_look_at_the_front_first_and_evenly_around():
    cameras = equator_cameras(np.array([-0.2, 0.0, -0.1]), np.array([0.2, 1.7, 0.1]), count=6, top_bottom=True)
    assert len(cameras) == 8
    np.testing.assert_allclose(cameras[0].direction, (0.0, 0.0, -1.0), atol=1e-12)
    np.testing.assert_allclose(cameras[3].direction, (0.0, 0.0, 1.0), atol=1e-12)
    azimuths = np.degrees([np.arctan2(-c.direction[0], -c.direction[2]) for c in cameras[:6]]) % 360.0
    np.testing.assert_allclose(np.diff(azimuths), 60.0, atol=1e-9)
    np.testing.assert_allclose(cameras[6].direction, (0.0, -1.0, 0.0))
    np.testing.assert_allclose(cameras[7].direction, (0.0, 1.0, 0.0))


def test_bake_of_rendered_texture_returns_it_and_reports_the_hidden_band(cylinder_views):
    """Identity: views rendered from a known texture bake back to it within 0.01 (max) where seen."""
    _, _, renders = cylinder_views
    size = 128
    texture = _smooth_texture(size)
    baked, weight = bake(reproject(texture, renders), renders, size)
    texels = texel_map(renders[0].surface, size)
    seen = weight.ravel()[texels.texels] > 0.0
    error = np.abs(baked.reshape(-1, 3)[texels.texels[seen]] - texture.reshape(-1, 3)[texels.texels[seen]])
    assert error.max() < 0.01 and error.mean() < 1e-3
    # Seen-by-no-view texels are exactly the band the box hides (0.5 cm of slack for the band's edge texels).
    height = texels.position[:, 1]
    assert not seen[(height > 0.255) & (height < 0.345)].any()
    assert seen[(height < 0.245) | (height > 0.355)].all()
    # Outside every chart the weight is 0 too.
    assert (weight[~texels.charts] == 0.0).all()


def test_side_views_are_reweighted_by_the_front_and_back_share(cylinder_views):
    _, _, renders = cylinder_views
    k = 3.0
    weights = view_weights(renders, k=k)
    plain = view_weights(renders, k=k, front_back=None)
    directions = np.array([r.camera.direction for r in renders])
    side = renders[1]
    rows, cols = np.nonzero(side.mask & (np.abs(side.position[..., 1] - 0.1) < 0.05))
    for row, col in zip(rows[::7], cols[::7]):
        point = side.position[row, col].astype(np.float64)
        normal = np.array([point[0], 0.0, point[2]]) / np.hypot(point[0], point[2])
        # on a cylinder (convex, the band far away) a view sees the point iff it faces it
        cosines = np.clip(-directions @ normal, 0.0, None)
        alpha = cosines**k
        expected = (1.0 - (alpha[0] + alpha[3]) / alpha.sum()) * alpha[1]
        assert abs(weights[1][row, col] - expected) < 0.02 + 0.1 * expected
        assert abs(plain[1][row, col] - alpha[1]) < 0.02 + 0.1 * alpha[1]
    front_rows, front_cols = np.nonzero(renders[0].mask)
    np.testing.assert_array_equal(weights[0][front_rows, front_cols], plain[0][front_rows, front_cols])


def test_bake_rejects_an_image_count_that_does_not_match_the_views(cylinder_views):
    _, _, renders = cylinder_views
    with pytest.raises(InvalidParameterError, match="2 images for 6 views"):
        bake([np.zeros((160, 160, 3))] * 2, renders, 64)
