"""The texture stage on the demo t-shirt, measured by this file's own code: chart texels found with
a KD-tree and barycentric tests, textures sampled with OpenImageIO, seams found from the mesh's
corners, stripe directions from gradient structure tensors, stripe edges located along the side
seam in 3D. Bounds stated here: 99.5 % of chart texels seen by six views, seam discontinuity of a
view-consistent bake 0.02, grain within 2 degrees, side-seam stripes within 2 mm, mirror error of a
symmetric print 0.01 (one without symmetry: above 0.05)."""

from __future__ import annotations

import dataclasses

import numpy as np
import OpenImageIO as oiio
import pytest
import warp as wp
from cuda_capture import captured_launch_runs
from pxr import Usd, UsdShade
from scipy.ndimage import binary_erosion, gaussian_filter
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from tailor_warp.texture import bake, equator_cameras, render_views, texel_map
from tailor_warp.texture.procedural import FabricDesign
from tailor_warp.texture.refine import refine
from tailor_warp.texture.stage import texture_garment, texture_garments, texture_size


@pytest.fixture(scope="module")
def outfit():
    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment

    body = build_body()
    return body, build_garment("tshirt", body)


def _samples(texture: np.ndarray, st: np.ndarray) -> np.ndarray:
    """Bilinear lookups with OpenImageIO (st: (0, 0) bottom-left; NDC y runs down)."""
    image = oiio.ImageBuf(np.ascontiguousarray(texture, dtype=np.float32))
    return np.array([image.interppixel_NDC(float(s), float(1.0 - t)) for s, t in st])


def _chart_mask(uv: np.ndarray, uv_faces: np.ndarray, size: int) -> np.ndarray:
    """Texel centres inside a UV triangle: candidates from a KD-tree of centroids, then barycentrics."""
    centres = np.stack(np.meshgrid((np.arange(size) + 0.5) / size, 1.0 - (np.arange(size) + 0.5) / size), axis=-1).reshape(-1, 2)
    tri = uv[uv_faces]
    _, candidates = cKDTree(tri.mean(axis=1)).query(centres, k=8)
    inside = np.zeros(len(centres), dtype=bool)
    for k in range(8):
        a, b, c = (tri[candidates[:, k], i] for i in range(3))
        v0, v1, v2 = b - a, c - a, centres - a
        d = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
        beta = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / d
        gamma = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / d
        inside |= (beta >= -1e-9) & (gamma >= -1e-9) & (beta + gamma <= 1 + 1e-9)
    return inside.reshape(size, size)


def _sewn_edges(garment) -> list[tuple[int, int, int, int, int, int]]:
    """(v0, v1, face a, face b, ...) for every mesh edge whose two faces see it through different uv points."""
    seen: dict[tuple[int, int], tuple[int, tuple[int, int]]] = {}
    out = []
    for f, (corners, uvs) in enumerate(zip(garment.faces.tolist(), garment.uv_faces.tolist())):
        for k in range(3):
            v0, v1, t0, t1 = corners[k], corners[(k + 1) % 3], uvs[k], uvs[(k + 1) % 3]
            key, sides = (min(v0, v1), max(v0, v1)), ((t0, t1) if v0 < v1 else (t1, t0))
            if key in seen:
                g, other = seen.pop(key)
                if other != sides:
                    out.append((key[0], key[1], g, f, other, sides))
            else:
                seen[key] = (f, sides)
    return out


def _nudged(garment, face: int, st: np.ndarray, texels: float, size: int) -> np.ndarray:
    centroid = garment.uv[garment.uv_faces[face]].mean(axis=0)
    toward = centroid - st
    return st + toward / np.linalg.norm(toward) * texels / size


def test_six_views_see_the_charts_and_the_refined_bake_agrees_across_seams(outfit):
    body, garment = outfit
    size = 512
    cameras = equator_cameras(garment.vertices.min(axis=0), garment.vertices.max(axis=0), count=6, resolution=384)
    renders = render_views(garment.vertices, garment.faces, garment.uv, garment.uv_faces, cameras,
                           occluders=[(body.vertices, body.faces)], device="cpu")
    # view-consistent images: a colour field of the 3D point, as synchronized diffusion aims for
    images = [0.5 + 0.4 * np.sin(np.stack([9 * r.position[..., 0], 7 * r.position[..., 1], 8 * r.position[..., 2]], -1))
              for r in renders]
    baked, weight = bake(images, renders, size)
    charts = _chart_mask(garment.uv.astype(np.float64), garment.uv_faces, size)
    seen = float((weight > 0)[charts].mean())
    assert seen >= 0.995, f"seen fraction {seen:.4f}"
    refined = refine(baked, weight, renders[0].surface, texel_map(renders[0].surface, size))
    assert np.isfinite(refined.texture).all() and refined.texture.min() >= 0.0 and refined.texture.max() <= 1.0
    differences = []
    for v0, v1, fa, fb, (a0, a1), (b0, b1) in _sewn_edges(garment)[::3]:
        for t in (0.25, 0.75):
            pa = garment.uv[a0] + t * (garment.uv[a1] - garment.uv[a0])
            pb = garment.uv[b0] + t * (garment.uv[b1] - garment.uv[b0])
            sa, sb = _samples(refined.texture, [_nudged(garment, fa, pa, 1.0, size), _nudged(garment, fb, pb, 1.0, size)])
            differences.append(np.abs(sa - sb).mean())
    assert np.mean(differences) < 0.02, f"seam discontinuity {np.mean(differences):.4f}"


def test_default_size_gives_ten_texels_per_centimetre(outfit):
    _, garment = outfit
    from tailor_warp.texture.render import garment_surface

    size = texture_size(garment_surface(garment.vertices, garment.faces, garment.uv, garment.uv_faces))
    corners = garment.vertices[garment.faces]
    area3d = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1).sum()
    t = garment.uv[garment.uv_faces].astype(np.float64)
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    area_uv = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    texels_per_cm = size * np.sqrt(area_uv / area3d) / 100.0
    assert size == 2048 and texels_per_cm >= 10.0 * 0.95  # within the slack of the 10/cm rule
    assert texels_per_cm / 2 < 10.0 * 0.95  # and the next size down would not be


def test_stripes_along_the_grain_follow_each_panels_grain_line(outfit):
    """With the whole layout turned 20 degrees the grain is no longer texture V; the stripes must turn too."""
    _, garment = outfit
    angle = np.radians(20.0)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    uv = ((garment.uv.astype(np.float64) - 0.5) * 0.62) @ turn.T + 0.5
    turned = dataclasses.replace(garment, uv=uv.astype(np.float32))
    size = 1024
    albedo = texture_garment(turned, FabricDesign("stripes", direction="along", stripe_cm=1.0, period_cm=2.0), size).fabric.albedo
    # a structure tensor of Gaussian derivatives (1.5 texels), so the stripes' texel steps do not bias it
    luminance = gaussian_filter(albedo @ np.array([0.2126, 0.7152, 0.0722]), 1.5)
    gy, gx = np.gradient(luminance)  # per texel: gx along +s, gy along -t
    charts = _chart_mask(uv, turned.uv_faces, size)
    graph = coo_matrix((np.ones(turned.uv_faces.size), (turned.uv_faces.ravel(), np.roll(turned.uv_faces, 1, axis=1).ravel())),
                       shape=(len(uv), len(uv)))
    labels = connected_components(graph, directed=False)[1]
    for chart in np.unique(labels):
        points = labels == chart
        rows = np.column_stack([garment.pattern_uv[points], np.ones(points.sum())])
        to_st = np.linalg.lstsq(rows, uv[points], rcond=None)[0]  # st = [u, v, 1] @ to_st
        grain = to_st[1] / np.linalg.norm(to_st[1])  # d st / d v: the grain line in texture space
        # this chart's interior texels, away from its border
        ring = uv[points]
        lo, hi = ring.min(axis=0), ring.max(axis=0)
        cols = ((np.arange(size) + 0.5) / size >= lo[0] + 0.02) & ((np.arange(size) + 0.5) / size <= hi[0] - 0.02)
        rows_in = (1.0 - (np.arange(size) + 0.5) / size >= lo[1] + 0.02) & (1.0 - (np.arange(size) + 0.5) / size <= hi[1] - 0.02)
        interior = binary_erosion(charts, iterations=4) & rows_in[:, None] & cols[None, :]
        gs, gt = gx[interior], -gy[interior]
        tensor = np.array([[np.sum(gs * gs), np.sum(gs * gt)], [np.sum(gs * gt), np.sum(gt * gt)]])
        across = np.linalg.eigh(tensor)[1][:, -1]  # the dominant gradient runs across the stripes
        stripe = np.array([-across[1], across[0]])
        error = np.degrees(np.arccos(min(1.0, abs(float(stripe @ grain)))))
        assert error < 2.0, f"chart {chart}: stripes {error:.2f} degrees off the grain"


@pytest.mark.parametrize("back_shift", [0.0, 0.007])
def test_stripes_across_the_grain_line_up_along_the_side_seam(outfit, back_shift):
    """Also with the back panel drawn 7 mm higher: the side seam, not the drawing, decides where its stripes go."""
    _, garment = outfit
    back_points = np.unique(garment.uv_faces[garment.panel_of_face == garment.panels.index("back")])
    pattern_uv = garment.pattern_uv.copy()
    pattern_uv[back_points, 1] += back_shift
    garment = dataclasses.replace(garment, pattern_uv=pattern_uv)
    size = 2048
    albedo = texture_garment(garment, FabricDesign("stripes", direction="across", stripe_cm=1.0, period_cm=2.5), size).fabric.albedo
    luminance = albedo @ np.array([0.2126, 0.7152, 0.0722])
    front, back = garment.panels.index("front"), garment.panels.index("back")
    edges = []
    for v0, v1, fa, fb, sa, sb in _sewn_edges(garment):
        panels = {int(garment.panel_of_face[fa]), int(garment.panel_of_face[fb])}
        d = garment.vertices[v1] - garment.vertices[v0]
        if panels == {front, back} and abs(d[1]) > 2 * np.hypot(d[0], d[2]) and garment.vertices[v0, 0] > 0:
            edges.append((v0, v1, fa, fb, sa, sb))  # the left side seam: vertical, between front and back
    assert len(edges) > 20
    samples = {"front": ([], []), "back": ([], [])}  # per side: heights on the seam (m), luminance there
    t = (np.arange(16) + 0.5) / 16
    for v0, v1, fa, fb, (a0, a1), (b0, b1) in edges:
        heights = garment.vertices[v0, 1] + t * (garment.vertices[v1, 1] - garment.vertices[v0, 1])
        for face, s0, s1 in ((fa, a0, a1), (fb, b0, b1)):
            side = "front" if garment.panel_of_face[face] == front else "back"
            st = np.array([_nudged(garment, face, garment.uv[s0] + x * (garment.uv[s1] - garment.uv[s0]), 1.5, size) for x in t])
            samples[side][0].extend(heights)
            samples[side][1].extend(_samples(luminance[..., None], st)[:, 0])
    level = 0.5 * (luminance.max() + luminance.min())
    edges_at = {}
    for side, (heights, values) in samples.items():
        order = np.argsort(heights)
        y, value = np.asarray(heights)[order], np.asarray(values)[order]
        i = np.flatnonzero(np.diff(np.sign(value - level)) != 0)
        edges_at[side] = y[i] + (level - value[i]) / (value[i + 1] - value[i]) * (y[i + 1] - y[i])  # stripe edges (m)
    a, b = edges_at["front"], edges_at["back"]
    span = np.ptp(samples["front"][0])
    assert len(a) >= 0.8 * 2 * span / 0.025 and len(a) == len(b), (len(a), len(b), span)
    offset = np.abs(a - b).max()
    print(f"side seam stripe offset {offset * 1000:.3f} mm over {len(a)} stripe edges")
    assert offset < 0.002, f"stripes meet {offset * 1000:.2f} mm apart across the side seam"


def _mirror_error(albedo: np.ndarray, garment) -> float:
    by_corners = {tuple(sorted(f)): i for i, f in enumerate(garment.faces.tolist())}
    pairs = []
    for i, face in enumerate(garment.faces.tolist()):
        mapped = [int(garment.mirror[v]) for v in face]
        j = by_corners.get(tuple(sorted(mapped))) if min(mapped) >= 0 else None
        if j is not None:
            pairs.append((i, j))
    pairs = pairs[::5]
    centroid = garment.uv[garment.uv_faces].mean(axis=1)
    a = _samples(albedo, centroid[[i for i, _ in pairs]])
    b = _samples(albedo, centroid[[j for _, j in pairs]])
    return float(np.abs(a - b).mean())


def test_symmetric_prints_mirror_under_x_to_minus_x(outfit):
    _, garment = outfit
    symmetric = texture_garment(garment, FabricDesign("camouflage", seed=3), 512).fabric.albedo
    free = texture_garment(garment, FabricDesign("camouflage", seed=3, symmetric=False), 512).fabric.albedo
    assert _mirror_error(symmetric, garment) < 0.01
    assert _mirror_error(free, garment) > 0.05


def test_texture_command_writes_wired_maps_and_a_valid_avatar(outfit, tmp_path):
    from tailor_warp.body import write_avatar
    from tailor_warp.cli import main
    from tailor_warp.usd.garment import material_path, write_garment_layer
    from tailor_warp.usd.stage import validation_errors

    body, garment = outfit
    avatar = write_avatar(tmp_path / "avatar.usda", body)
    write_garment_layer(avatar, garment)
    assert main(["texture", str(tmp_path), "--pattern", "solid", "--colors", "red", "--size", "256"]) == 0
    textures = tmp_path / "garments" / "textures"
    for name in ("albedo.jpg", "normal.png", "roughness.png"):
        assert (textures / f"tshirt_{name}").is_file(), name
    assert validation_errors(avatar) == []
    stage = Usd.Stage.Open(str(avatar))
    surface = UsdShade.Shader(stage.GetPrimAtPath(f"{material_path('tshirt')}/Surface"))

    def source(input_name: str) -> UsdShade.Shader:
        connected = surface.GetInput(input_name).GetConnectedSources()[0][0]
        return UsdShade.Shader(connected.source.GetPrim())

    normal = source("normal")
    assert normal.GetInput("file").Get().path.endswith("tshirt_normal.png")
    assert normal.GetInput("sourceColorSpace").Get() == "raw"
    assert tuple(normal.GetInput("scale").Get()) == (2, 2, 2, 1) and tuple(normal.GetInput("bias").Get()) == (-1, -1, -1, 0)
    assert source("roughness").GetInput("file").Get().path.endswith("tshirt_roughness.png")
    assert source("diffuseColor").GetInput("sourceColorSpace").Get() == "sRGB"
    prim = stage.GetPrimAtPath("/Avatar/Garments/tshirt")
    assert prim.GetAttribute("tailor:physics:arealDensity").Get() == pytest.approx(0.14)  # the cotton preset's
    albedo = np.asarray(oiio.ImageBuf(str(textures / "tshirt_albedo.jpg")).get_pixels(oiio.FLOAT))
    assert albedo.shape == (256, 256, 3)  # --size
    red = np.array([0.85, 0.1, 0.1])
    assert (np.abs(albedo - red).max(axis=2) < 0.03).mean() > 0.9  # the colour asked for (a 2 % mottle on it)

    assert main(["texture", str(tmp_path), "--garment", "nope"]) == 2
    assert main(["texture", str(tmp_path), "--colors", "#12"]) == 2


def test_a_knit_is_ribbed_at_its_hem_and_cuffs(outfit):
    _, garment = outfit
    size = 512
    knit = texture_garment(garment, FabricDesign("jersey", material="knit"), size)
    plain = texture_garment(dataclasses.replace(garment, boundaries={}), FabricDesign("jersey", material="knit"), size)
    changed = np.abs(knit.fabric.normal - plain.fabric.normal).max(axis=2) > 0.01
    edge = np.concatenate([loop for label, loops in garment.boundaries.items() if label == "hem" or label.startswith("cuff")
                           for loop in loops])
    inside = knit.texels.texels
    distance = cKDTree(garment.vertices[edge]).query(knit.texels.position)[0]
    assert changed.ravel()[inside[distance < 0.02]].mean() > 0.95  # rib where the edge is near
    assert changed.ravel()[inside[distance > 0.06]].mean() < 0.01  # jersey elsewhere


def test_a_chest_decal_lands_on_the_front_through_the_projection(outfit):
    from tailor_warp.texture.decal import PLACEMENT_HEIGHT, apply_decal

    body, garment = outfit
    size = 512
    texture = texture_garment(garment, FabricDesign("solid", colors=[(1.0, 1.0, 1.0)]), size)
    decal = np.zeros((64, 64, 4), np.float32)
    decal[..., 0] = decal[..., 3] = 1.0  # an opaque red square
    albedo, landed = apply_decal(texture.fabric.albedo, garment, decal, "chest", 16.0, [(body.vertices, body.faces)], "cpu")
    assert landed > 0.99
    points = texture.texels.position
    lo, hi = garment.vertices.min(axis=0), garment.vertices.max(axis=0)
    centre = lo[1] + PLACEMENT_HEIGHT * (hi[1] - lo[1])
    front = points[:, 2] > np.median(garment.vertices[:, 2])
    colour = albedo.reshape(-1, 3)[texture.texels.texels]
    red = np.all(np.abs(colour - (1.0, 0.0, 0.0)) < 0.05, axis=1)
    white = np.all(colour > 0.9, axis=1)
    inside = front & (np.abs(points[:, 0]) < 0.07) & (np.abs(points[:, 1] - centre) < 0.07)
    outside = (np.abs(points[:, 0]) > 0.09) | (np.abs(points[:, 1] - centre) > 0.09) | ~front
    assert red[inside].mean() > 0.98 and white[outside].mean() > 0.98


def test_garments_textured_in_threads_get_the_maps_they_get_one_at_a_time(outfit):
    _, garment = outfit
    designs = [FabricDesign("denim", seed=1), FabricDesign("camouflage", seed=2), FabricDesign("stripes", direction="along")]
    garments = [garment] * len(designs)
    together = texture_garments([None] * 3, garments, designs=designs, device="cpu", size=256, threads=3)
    for design, texture in zip(designs, together):
        alone = texture_garments([None], [garment], designs=[design], device="cpu", size=256, threads=1)[0]
        assert texture.figures["pattern"] == design.kind
        for name in ("albedo", "normal", "roughness"):
            np.testing.assert_array_equal(getattr(texture, name), getattr(alone, name), err_msg=f"{design.kind} {name}")


@pytest.mark.skipif(not wp.is_cuda_available(), reason="needs a CUDA device")
def test_garments_textured_in_threads_on_cuda_leave_the_device_on_its_stream_so_a_capture_can_begin(outfit):
    """The texels are rasterised on the calling thread and only numpy runs in the pool: threads entering
    ``array.numpy()``'s stream scopes at once left the device on the null stream, where a graph capture
    fails ("unknown stream")."""
    _, garment = outfit
    cuda = wp.get_device("cuda:0")
    stream = cuda.stream
    designs = [FabricDesign("denim", seed=1), FabricDesign("camouflage", seed=2), FabricDesign("jersey", material="knit")]
    for _ in range(3):
        texture_garments([None] * 3, [garment] * 3, designs=designs, device="cuda:0", size=256, threads=3)
    assert cuda.stream is stream
    assert captured_launch_runs("cuda:0")
