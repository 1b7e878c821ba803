"""The preview ray caster against independent references: analytic areas, convex hulls, a brute-force
numpy ray/triangle intersection and point-in-triangle tests on the pixel centres."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
import trimesh
import warp as wp
from cuda_capture import captured_launch_runs
from scipy.spatial import ConvexHull

from tailor_warp.errors import InvalidMeshError, InvalidParameterError
from tailor_warp.preview import (
    GARMENT_PALETTE,
    SKIN,
    VIEWS,
    PreviewMesh,
    avatar_meshes,
    cast_rays,
    mesh_bounds,
    render_previews,
    render_view,
    view_camera,
)


def _sphere(radius: float = 0.5, center=(0.0, 0.0, 0.0)) -> PreviewMesh:
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    return PreviewMesh(mesh.vertices + np.asarray(center), mesh.faces, (0.8, 0.3, 0.2))


def _camera(meshes, view, width, height):
    lo, hi = mesh_bounds(meshes)
    return view_camera(lo, hi, view, width, height)


def _image_coordinates(camera) -> np.ndarray:
    """(H, W, 2) pixel centres in the image plane's (right, up) coordinates."""
    origins = camera.pixel_origins() - camera.position
    return np.stack([origins @ camera.right, origins @ camera.up], axis=-1)


def _brute_force_ray(vertices, faces, origin, direction):
    """Nearest hit (t, face) of one ray over all triangles, Moller-Trumbore in float64."""
    p0, p1, p2 = (vertices[faces[:, k]] for k in range(3))
    e1, e2 = p1 - p0, p2 - p0
    pvec = np.cross(direction, e2)
    det = np.einsum("fd,fd->f", e1, pvec)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = origin - p0
    u = np.einsum("fd,fd->f", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    v = (qvec @ direction) * inv
    t = np.einsum("fd,fd->f", e2, qvec) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    if not hit.any():
        return np.inf, -1
    face = int(np.argmin(np.where(hit, t, np.inf)))
    return float(t[face]), face


def test_sphere_silhouette_matches_the_projected_hull_and_the_disc():
    sphere = _sphere(0.5)
    camera = _camera([sphere], "front", 241, 241)
    hits = cast_rays([sphere], camera, device="cpu")
    covered = (hits.mesh == 0).sum() * camera.pixel_size() ** 2
    # An orthographic view of a convex polyhedron covers exactly the convex hull of its projected
    # vertices; pixel counting errs by a fraction of (perimeter x pixel size).
    hull = ConvexHull(sphere.vertices[:, :2])
    assert abs(covered - hull.volume) < 0.25 * hull.area * camera.pixel_size()
    assert covered == pytest.approx(np.pi * 0.5**2, rel=0.01)  # the icosphere is close to round
    assert np.all(np.isinf(hits.depth[hits.mesh < 0])) and np.all(hits.face[hits.mesh < 0] == -1)


def test_hits_match_a_brute_force_intersection():
    sphere = _sphere(0.5, center=(0.1, 0.2, -0.3))
    camera = _camera([sphere], "three_quarter", 61, 61)
    hits = cast_rays([sphere], camera, device="cpu")
    origins = camera.pixel_origins()
    rng = np.random.default_rng(3)
    pixels = [(30, 30)] + [tuple(p) for p in rng.integers(0, 61, size=(40, 2))]
    for row, col in pixels:
        t, face = _brute_force_ray(sphere.vertices, sphere.faces, origins[row, col], camera.direction)
        if face < 0:
            assert hits.mesh[row, col] == -1
            continue
        assert hits.mesh[row, col] == 0 and hits.face[row, col] == face
        assert hits.depth[row, col] == pytest.approx(t, rel=1e-5)
        corners = sphere.vertices[sphere.faces[face]]
        point = hits.barycentric[row, col] @ corners
        np.testing.assert_allclose(point, origins[row, col] + t * camera.direction, atol=1e-5)
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        normal /= np.linalg.norm(normal)
        np.testing.assert_allclose(hits.normal[row, col], normal, atol=1e-5)  # outward: faces the camera


def test_centre_pixel_depth_and_normal_of_a_sphere():
    radius = 0.5
    sphere = _sphere(radius)
    camera = _camera([sphere], "front", 101, 101)
    hits = cast_rays([sphere], camera, device="cpu")
    point = camera.pixel_origins()[50, 50] + hits.depth[50, 50] * camera.direction
    # Inscribed facets sit at most r (1 - cos(half the largest edge angle)) inside the sphere.
    edges = sphere.vertices[sphere.faces[:, [1, 2, 0]]] - sphere.vertices[sphere.faces]
    sag = radius * (1 - np.cos(np.linalg.norm(edges, axis=2).max() / radius))
    assert radius - sag <= point[2] <= radius + 1e-6
    np.testing.assert_allclose(point[:2], 0.0, atol=1e-6)
    assert hits.normal[50, 50] @ np.array([0.0, 0.0, 1.0]) > np.cos(np.radians(8))


def test_triangle_coverage_matches_point_in_triangle_on_pixel_centres():
    corners = np.array([[-0.8, -0.6, 0.3], [0.7, -0.2, -0.5], [-0.1, 0.9, 0.6]])  # tilted to every view
    triangle = PreviewMesh(corners, np.array([[0, 1, 2]]))
    for view in ("front", "side", "three_quarter"):
        camera = _camera([triangle], view, 90, 70)
        covered = cast_rays([triangle], camera, device="cpu").mesh == 0
        pixels = _image_coordinates(camera)
        projected = np.stack([(corners - camera.position) @ camera.right, (corners - camera.position) @ camera.up], axis=1)
        edge_sides = []
        for k in range(3):
            a, b = projected[k], projected[(k + 1) % 3]
            edge = b - a
            cross = edge[0] * (pixels[..., 1] - a[1]) - edge[1] * (pixels[..., 0] - a[0])
            edge_sides.append(cross / np.linalg.norm(edge))  # signed distance to the edge's line
        edge_sides = np.stack(edge_sides)
        inside = np.all(edge_sides >= 0, axis=0) | np.all(edge_sides <= 0, axis=0)
        on_edge = np.abs(edge_sides).min(axis=0) < 1e-5
        assert inside.sum() > 100  # the triangle is not degenerate in this view
        assert np.array_equal(covered[~on_edge], inside[~on_edge]), view


def test_views_follow_the_axis_conventions():
    """Front looks from +Z with +X on the right and +Y up; back and side follow from there."""
    marker = _sphere(0.1, center=(0.6, 0.5, 0.0))  # to the body's left (+X), high up
    body = _sphere(0.4, center=(0.0, 0.0, 0.3))  # toward the front (+Z)
    meshes = [body, marker]
    for view, marker_right, body_right in (("front", True, None), ("back", False, None), ("side", None, False)):
        hits = cast_rays(meshes, _camera(meshes, view, 80, 80), device="cpu")
        rows, cols = np.nonzero(hits.mesh == 1)
        assert rows.mean() < 40  # +Y is up in every upright view
        if marker_right is not None:
            assert (cols.mean() > 40) == marker_right, view
        if body_right is not None:  # from +X the front (+Z) is on the image's left
            assert (np.nonzero(hits.mesh == 0)[1].mean() > 40) == body_right, view


def test_front_and_back_views_are_mirror_images():
    box = trimesh.creation.box([0.5, 1.0, 0.3])
    cone = trimesh.creation.cone(0.15, 0.5)
    cone.apply_translation([0.45, 0.2, 0.1])
    meshes = [PreviewMesh(box.vertices, box.faces), _sphere(0.2, (0.35, 0.55, 0.0)), PreviewMesh(cone.vertices, cone.faces)]
    front = cast_rays(meshes, _camera(meshes, "front", 120, 160), device="cpu").mesh >= 0
    back = cast_rays(meshes, _camera(meshes, "back", 120, 160), device="cpu").mesh >= 0
    assert (front != front[:, ::-1]).mean() > 0.05  # the scene is asymmetric, so the test means something
    assert (back != front[:, ::-1]).sum() <= 0.002 * front.sum()


def test_shading_keeps_each_mesh_base_colour():
    square = trimesh.creation.box([1.0, 1.0, 0.01])
    color = (0.8, 0.35, 0.1)
    image = render_view([PreviewMesh(square.vertices, square.faces, color)], "front", 40, 40, device="cpu")
    # Lighting scales linear RGB by one factor per pixel, so the channel ratios of the base colour survive.
    linear = lambda c: np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)  # the sRGB curve
    pixel = linear(image[20, 20] / 255.0)
    base = linear(np.asarray(color))
    np.testing.assert_allclose(pixel / pixel[0], base / base[0], atol=0.03)
    assert np.allclose(image[0, 0], np.round(np.asarray((0.93, 0.93, 0.95)) * 255), atol=1)  # background


def test_texture_is_looked_up_at_the_interpolated_uv():
    """A quad textured with four coloured quadrants: st (0, 0) is the texture's bottom-left texel."""
    vertices = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uv = (vertices[:, :2] + 1.0) / 2.0
    texture = np.zeros((8, 8, 3), dtype=np.uint8)
    texture[:4, :4] = (255, 0, 0)  # top-left: red
    texture[:4, 4:] = (0, 255, 0)  # top-right: green
    texture[4:, :4] = (0, 0, 255)  # bottom-left: blue
    texture[4:, 4:] = (255, 255, 0)  # bottom-right: yellow
    quad = PreviewMesh(vertices, faces, uv=uv, uv_faces=faces, texture=texture)
    image = render_view([quad], "front", 64, 64, device="cpu").astype(int)
    quarter = {"top-left": image[18, 18], "top-right": image[18, 46], "bottom-left": image[46, 18], "bottom-right": image[46, 46]}
    assert quarter["top-left"][0] > 100 and quarter["top-left"][1:].max() < 30
    assert quarter["top-right"][1] > 100 and quarter["top-right"][[0, 2]].max() < 30
    assert quarter["bottom-left"][2] > 100 and quarter["bottom-left"][:2].max() < 30
    assert min(quarter["bottom-right"][:2]) > 100 and quarter["bottom-right"][2] < 30
    # Seen from the back the same quad shows its texture mirrored.
    back = render_view([quad], "back", 64, 64, device="cpu").astype(int)
    assert back[18, 46][0] > 100 and back[18, 46][1:].max() < 30


def test_render_previews_writes_readable_pngs(tmp_path):
    meshes = [_sphere(0.3, (0.0, 1.5, 0.0)), PreviewMesh(*_box_arrays(), (0.2, 0.4, 0.8))]
    paths = render_previews(meshes, tmp_path / "previews", width=48, height=64, device="cpu", threads=3)
    assert [p.name for p in paths] == ["preview_front.png", "preview_side.png", "preview_back.png", "preview_sheet.png"]
    alone = {view: render_view(meshes, view, 48, 64, device="cpu") for view in ("front", "side", "back")}  # one at a time
    for path in paths:
        source = oiio.ImageInput.open(str(path))
        assert source is not None, oiio.geterror()
        spec = source.spec()
        pixels = source.read_image(format=oiio.UINT8)
        source.close()
        assert spec.nchannels == 3 and spec.format == oiio.UINT8
        view = path.stem.removeprefix("preview_")
        if view in alone:  # rendered in threads, each view is the one rendered alone
            assert np.array_equal(pixels, alone[view]), view
        if path.name == "preview_sheet.png":
            assert (spec.width, spec.height) == (3 * 48 + 4 * 8, 64 + 2 * 8)
        else:
            assert (spec.width, spec.height) == (48, 64)
    assert not [p for p in (tmp_path / "previews").iterdir() if p.name.startswith(".")]  # no temporary files left


@pytest.mark.skipif(not wp.is_cuda_available(), reason="needs a CUDA device")
def test_previews_on_cuda_leave_the_device_on_its_stream_so_a_capture_can_begin(tmp_path):
    """Rendered in threads, the views' ``array.numpy()`` scopes interleave on the one device stream and
    left it on the null stream, where simcheck's graph capture failed ("unknown stream")."""
    meshes = [_sphere(0.3, (0.0, 1.5, 0.0)), PreviewMesh(*_box_arrays(), (0.2, 0.4, 0.8))]
    cuda = wp.get_device("cuda:0")
    stream = cuda.stream
    for _ in range(4):
        render_previews(meshes, tmp_path / "previews", width=96, height=128, device="cuda:0", threads=3)
    assert cuda.stream is stream
    assert captured_launch_runs("cuda:0")


def _box_arrays():
    box = trimesh.creation.box([0.5, 1.0, 0.3])
    return box.vertices + [0.0, 0.75, 0.0], box.faces


def test_avatar_meshes_colour_the_body_and_each_garment():
    from types import SimpleNamespace

    sphere = _sphere()
    body = SimpleNamespace(vertices=sphere.vertices, faces=sphere.faces)
    garment = SimpleNamespace(vertices=sphere.vertices * 1.1, faces=sphere.faces, uv=sphere.vertices[:, :2], uv_faces=sphere.faces)
    texture = np.zeros((4, 4, 3), dtype=np.uint8)
    meshes = avatar_meshes(body, [garment, garment, garment], garment_colors=[(0.1, 0.2, 0.3), None], garment_textures=[None, None, texture])
    assert [m.color for m in meshes] == [SKIN, (0.1, 0.2, 0.3), GARMENT_PALETTE[1], GARMENT_PALETTE[2]]
    assert meshes[3].texture is texture and meshes[1].texture is None
    # Drawn together the outer garment hides the body; only the garment's colour shows.
    hits = cast_rays(meshes[:2], _camera(meshes[:2], "front", 32, 32), device="cpu")
    assert set(np.unique(hits.mesh)) == {-1, 1}


def test_bad_input_is_rejected_with_a_message():
    sphere = _sphere()
    with pytest.raises(InvalidParameterError, match="empty"):
        render_view([], "front", 8, 8)
    with pytest.raises(InvalidParameterError, match="unknown preview view 'frnt'.*front"):
        render_view([sphere], "frnt", 8, 8)
    bad = sphere.vertices.copy()
    bad[0, 0] = np.nan
    with pytest.raises(InvalidMeshError, match="NaN"):
        render_view([PreviewMesh(bad, sphere.faces)], "front", 8, 8)
    with pytest.raises(InvalidMeshError, match="index vertices"):
        render_view([PreviewMesh(sphere.vertices, sphere.faces + len(sphere.vertices))], "front", 8, 8)
    with pytest.raises(InvalidMeshError, match="uv"):
        render_view([PreviewMesh(sphere.vertices, sphere.faces, texture=np.zeros((2, 2, 3)))], "front", 8, 8)
    with pytest.raises(InvalidParameterError, match="color"):
        render_view([PreviewMesh(sphere.vertices, sphere.faces, color=(2.0, 0.0, 0.0))], "front", 8, 8)
    assert set(VIEWS) >= {"front", "back", "side"}
