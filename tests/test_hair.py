"""The hair stage: grooms measured by code of their own (libigl distances, trimesh rays, UsdSkel skinning).

Fast set: a handful of styles at a few thousand strands on the default body; the full style x
length x body matrix is in test_hair_slow.py.
"""

from __future__ import annotations

import dataclasses
import json

import igl
import numpy as np
import pytest
import trimesh
import warp as wp
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from tailor_warp.body import build_body, pose_skeleton, write_avatar
from tailor_warp.errors import InvalidParameterError
from tailor_warp.hair import CURLS, LENGTHS_M, STYLES, grow_hair, nominal_length, write_hair_layer
from tailor_warp.hair.color import melanin_from_color
from tailor_warp.posing import rest_local
from tailor_warp.spec import HairSpec
from tailor_warp.usd.body import REST_ANIMATION_PATH, SKELETON_PATH
from tailor_warp.usd.hair import HAIR_PATH
from tailor_warp.usd.stage import validation_errors

STRANDS = 2500


@pytest.fixture(scope="module")
def body():
    return build_body()


@pytest.fixture(scope="module")
def tshirt(body):
    from tailor_warp.garments import build_garment

    return build_garment("tshirt", body, device="cpu")


@pytest.fixture(scope="module")
def long_hair_on_shirt(body, tshirt):
    return grow_hair(HairSpec(style="straight", length="long", facial_hair="beard"), body, [tshirt], strands=STRANDS, seed=3)


def signed_distance_igl(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(signed distances, closest points): libigl's winding-number sign, negative inside."""
    sd, _, closest, _ = igl.signed_distance(points.astype(np.float64), vertices, faces.astype(np.int64),
                                         sign_type=igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
    return sd, closest


def covered_by_garment(points: np.ndarray, body, garment, reach: float = 0.04) -> np.ndarray:
    """True for points under the garment: a ray from the point away from the body (from its
    closest body point through it) meets the garment within ``reach`` (the shirt stands at most
    about 4 cm off this body), and the point lies behind its closest garment triangle (the
    garment's triangles face outward), so a point resting on a curled collar is not counted."""
    _, closest = signed_distance_igl(points, body.vertices, body.faces)
    out = points - closest
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)
    mesh = trimesh.Trimesh(garment.vertices, garment.faces, process=False)
    hits, rays, _ = mesh.ray.intersects_location(points, out, multiple_hits=False)
    covered = np.zeros(len(points), dtype=bool)
    near = np.linalg.norm(hits - points[rays], axis=1) < reach
    covered[rays[near]] = True
    _, face, on_garment = igl.point_mesh_squared_distance(points, garment.vertices, garment.faces.astype(np.int64))
    behind = np.einsum("nd,nd->n", points - on_garment, mesh.face_normals[face]) < 0.0
    return covered & behind


def curl_turns_per_10cm(strand: np.ndarray, window: int) -> float:
    """Turns of ``strand`` about its own centreline (a moving average over ``window`` points, one
    curl period) per 10 cm of that centreline, from the summed signed angles of the offsets."""
    h = max(1, window // 2)
    count = len(strand)
    centre = np.array([strand[max(0, i - h) : i + h + 1].mean(axis=0) for i in range(count)])
    offset = strand - centre
    tangent = np.gradient(centre, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    offset -= np.einsum("nd,nd->n", offset, tangent)[:, None] * tangent
    inner = slice(h, count - h)
    o, t = offset[inner], tangent[inner]
    angle = np.arctan2(np.einsum("nd,nd->n", np.cross(o[:-1], o[1:]), t[:-1]), np.einsum("nd,nd->n", o[:-1], o[1:]))
    axis = np.linalg.norm(np.diff(centre[inner], axis=0), axis=1).sum()
    return float(abs(angle.sum()) / (2 * np.pi) / max(axis / 0.1, 1e-9))


def _all_points(hair) -> np.ndarray:
    return np.concatenate([g.points.reshape(-1, 3) for g in hair.grooms]).astype(np.float64)


def test_no_strand_point_inside_the_body_or_under_the_shirt(body, tshirt, long_hair_on_shirt):
    points = _all_points(long_hair_on_shirt)
    sd, _ = signed_distance_igl(points, body.vertices, body.faces)
    assert sd.min() > -0.001, f"deepest strand point {sd.min() * 1e3:.2f} mm inside the body"
    scalp = long_hair_on_shirt.groom("Scalp").points.reshape(-1, 3).astype(np.float64)
    near_shirt = np.sqrt(igl.point_mesh_squared_distance(scalp, tshirt.vertices, tshirt.faces.astype(np.int64))[0]) < 0.02
    assert near_shirt.sum() > 500  # the long hair really lies on the shirt (the check below can fail)
    covered = covered_by_garment(scalp, body, tshirt)
    assert covered.sum() == 0, f"{covered.sum()} strand points lie under the shirt"


def test_hair_grown_without_the_shirt_goes_under_it(body, tshirt):
    # the garment check above is not vacuous: the same groom ignoring the shirt is caught by it
    hair = grow_hair(HairSpec(style="straight", length="long"), body, [], strands=STRANDS, seed=3)
    covered = covered_by_garment(hair.groom("Scalp").points.reshape(-1, 3).astype(np.float64), body, tshirt)
    assert covered.sum() > 100


def test_roots_lie_on_the_scalp(body, long_hair_on_shirt):
    scalp = np.zeros(len(body.vertices), dtype=bool)
    scalp[body.scalp] = True
    scalp_faces = body.faces[scalp[body.faces].all(axis=1)].astype(np.int64)
    for name in ("Scalp", "ScalpGuides"):
        roots = long_hair_on_shirt.groom(name).points[:, 0].astype(np.float64)
        distance = np.sqrt(igl.point_mesh_squared_distance(roots, body.vertices, scalp_faces)[0])
        assert distance.max() < 0.001, f"{name}: a root is {distance.max() * 1e3:.2f} mm from the scalp"


def test_face_hair_grows_on_the_face_below_the_eyes(body, long_hair_on_shirt):
    beard = long_hair_on_shirt.groom("FacialHair").points[:, 0].astype(np.float64)
    brows = long_hair_on_shirt.groom("Eyebrows").points[:, 0].astype(np.float64)
    eye_y = body.skeleton.rest_world[body.skeleton.joint_names.index("eye_L"), 1, 3]
    assert (beard[:, 1] < eye_y).all() and (beard[:, 2] > 0.0).all()
    assert (brows[:, 1] > eye_y).all() and (brows[:, 1] < eye_y + 0.04).all()
    assert (brows[:, 0] > 0).sum() > 0.4 * len(brows) and (brows[:, 0] < 0).sum() > 0.4 * len(brows)


@pytest.mark.parametrize(("style", "length"), [("straight", "long"), ("short", "short"), ("curly", "shoulder"),
                                               ("bun", "long"), ("mohawk", "long")])
def test_strand_lengths_within_ten_percent_of_the_style(body, style, length):
    spec = HairSpec(style=style, length=length)
    hair = grow_hair(spec, body, strands=1500, seed=1)
    scalp = hair.groom("Scalp")
    measured = np.linalg.norm(np.diff(scalp.points.astype(np.float64), axis=1), axis=2).sum(axis=1)
    nominal = STYLES[style].length_m if STYLES[style].length_m is not None else LENGTHS_M[length]
    assert nominal_length(spec) == pytest.approx(nominal)
    ratio = measured / nominal
    assert ratio.min() > 0.9 and ratio.max() < 1.1, f"{style}: length ratios {ratio.min():.3f}..{ratio.max():.3f}"


@pytest.mark.parametrize(("style", "length"), [("curly", "shoulder"), ("wavy", "long"), ("straight", "long")])
def test_curl_turns_measured_from_the_strands(body, style, length):
    hair = grow_hair(HairSpec(style=style, length=length), body, strands=800, seed=2)
    scalp = hair.groom("Scalp")
    curl = CURLS[STYLES[style].curl]
    if curl.period_m[1] == 0.0:  # straight: measure with a 5 cm window, expect (almost) no turning
        turns = [curl_turns_per_10cm(s, 9) for s in scalp.points[:200].astype(np.float64)]
        assert np.median(turns) < 0.5
        return
    radius, period = np.mean(curl.radius_m), np.mean(curl.period_m)
    axis_step = nominal_length(hair.spec) / np.hypot(1.0, 2 * np.pi * radius / period) / (scalp.points_per_strand - 1)
    window = round(period / axis_step)
    turns = np.array([curl_turns_per_10cm(s, window) for s in scalp.points[:200].astype(np.float64)])
    low, high = curl.turns_per_10cm
    assert low * 0.8 <= np.median(turns) <= high * 1.2, f"{style}: median {np.median(turns):.2f} turns / 10 cm"
    assert ((turns > low * 0.6) & (turns < high * 1.4)).mean() > 0.8


def test_same_seed_same_groom_other_seed_another(body):
    spec = HairSpec(style="wavy", length="chin")
    a, b = (grow_hair(spec, body, strands=600, seed=5) for _ in range(2))
    c = grow_hair(spec, body, strands=600, seed=6)
    for ga, gb in zip(a.grooms, b.grooms):
        np.testing.assert_array_equal(ga.points, gb.points)
    assert not np.allclose(a.groom("Scalp").points, c.groom("Scalp").points)


def test_bad_density_and_strand_count_are_named(body):
    with pytest.raises(InvalidParameterError, match="hair density 'ultra'"):
        grow_hair(HairSpec(), body, density="ultra")
    with pytest.raises(InvalidParameterError, match="strands=0"):
        grow_hair(HairSpec(), body, strands=0)


def test_melanin_orders_colours_like_pigment():
    black, brown, blonde = (melanin_from_color(c) for c in ((0.04, 0.03, 0.03), (0.3, 0.19, 0.1), (0.86, 0.73, 0.46)))
    red = melanin_from_color((0.65, 0.3, 0.15))
    assert black[0] > brown[0] > blonde[0]
    assert red[1] > brown[1]


@pytest.fixture(scope="module")
def avatar_with_hair(body, long_hair_on_shirt, tmp_path_factory):
    path = write_avatar(tmp_path_factory.mktemp("hair") / "avatar.usda", body)
    write_hair_layer(path, long_hair_on_shirt, body)
    return path


def test_hair_layer_validates_and_follows_the_basis_curves_rules(avatar_with_hair, long_hair_on_shirt):
    assert validation_errors(avatar_with_hair) == []
    assert validation_errors(avatar_with_hair.parent / "hair.usdc") == []
    stage = Usd.Stage.Open(str(avatar_with_hair))
    payload = stage.GetRootLayer().GetPrimAtPath(HAIR_PATH).payloadList.explicitItems[0]
    assert payload.assetPath == "./hair.usdc"  # crate, brought in as a payload
    for groom in long_hair_on_shirt.grooms:
        curves = UsdGeom.BasisCurves(stage.GetPrimAtPath(f"{HAIR_PATH}/{groom.name}"))
        assert (curves.GetTypeAttr().Get(), curves.GetBasisAttr().Get(), curves.GetWrapAttr().Get()) == ("cubic", "catmullRom", "pinned")
        points = np.asarray(curves.GetPointsAttr().Get())
        counts = np.asarray(curves.GetCurveVertexCountsAttr().Get())
        widths = np.split(np.asarray(curves.GetWidthsAttr().Get()), np.cumsum(counts)[:-1])
        assert curves.GetWidthsInterpolation() == "vertex" and counts.sum() == len(points)
        assert (counts >= 2).all() and counts.max() <= groom.points_per_strand  # simplified strands: counts vary
        assert all((np.diff(w) < 0).all() for w in widths) and all(50e-6 < w[0] < 100e-6 for w in widths)
        extent = np.asarray(curves.GetExtentAttr().Get())
        assert (points >= extent[0] - 1e-6).all() and (points <= extent[1] + 1e-6).all()
        assert curves.GetPurposeAttr().Get() == ("guide" if groom.name == "ScalpGuides" else "render")
        primvars = UsdGeom.PrimvarsAPI(curves)
        for name in ("melanin", "melanin_redness"):
            primvar = primvars.GetPrimvar(name)
            assert primvar.GetInterpolation() == "uniform" and len(primvar.Get()) == len(counts)
        color = primvars.GetPrimvar("displayColor")
        assert color.GetInterpolation() == "constant" and np.allclose(color.Get()[0], groom.color_rgb)
        binding = UsdSkel.BindingAPI(curves.GetPrim())
        assert binding.GetInheritedSkeleton().GetPath() == SKELETON_PATH  # bound on /Avatar, inherited
        assert binding.GetJointIndicesPrimvar().GetInterpolation() == "constant"


def test_posing_the_head_moves_the_hair_rigidly_with_usdskel_skinning(body, avatar_with_hair):
    stage = Usd.Stage.Open(str(avatar_with_hair))
    head = body.skeleton.joint_names.index("head")
    rotations = np.tile(np.eye(3), (len(body.skeleton.joint_names), 1, 1))
    c, s = np.cos(0.5), np.sin(0.5)
    rotations[head] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]  # turn the head 29 degrees about its own axis
    local = rest_local(body.skeleton)
    local[:, :3, :3] = local[:, :3, :3] @ rotations
    UsdSkel.Animation(stage.GetPrimAtPath(REST_ANIMATION_PATH)).SetTransforms(
        Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in local]), Usd.TimeCode.Default())
    skeleton = UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath(SKELETON_PATH))  # a shot binds its animation
    skeleton.CreateAnimationSourceRel().SetTargets([Sdf.Path(REST_ANIMATION_PATH)])
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/Avatar")), Usd.PrimDefaultPredicate)
    transforms = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(SKELETON_PATH))).ComputeSkinningTransforms(
        Usd.TimeCode.Default())
    posed_world = pose_skeleton(body.skeleton, rotations)
    rigid = posed_world[head] @ np.linalg.inv(body.skeleton.rest_world[head])  # our own posing, column vectors
    for name in ("Scalp", "FacialHair", "Eyebrows"):
        prim = stage.GetPrimAtPath(f"{HAIR_PATH}/{name}")
        rest = UsdGeom.BasisCurves(prim).GetPointsAttr().Get()
        skinned = Vt.Vec3fArray(rest)
        assert cache.GetSkinningQuery(prim).ComputeSkinnedPoints(transforms, skinned, Usd.TimeCode.Default())
        rest, skinned = np.asarray(rest, dtype=np.float64), np.asarray(skinned, dtype=np.float64)
        expected = rest @ rigid[:3, :3].T + rigid[:3, 3]
        assert np.abs(skinned - rest).max() > 0.02  # the hair really moved
        assert np.abs(skinned - expected).max() < 1e-4


@pytest.mark.parametrize(("prompt", "style", "length", "facial"), [
    ("long wavy red hair", "wavy", "long", "none"),
    ("a bald man with a full beard", "bald", "bald", "full-beard"),
])
def test_parser_words_reach_the_hair_layer(body, tmp_path, prompt, style, length, facial):
    from tailor_warp.parse import parse_prompt
    from tailor_warp.parse.lexicon import HAIR_COLOR_WORDS

    spec = parse_prompt(prompt).spec.hair
    path = write_avatar(tmp_path / "avatar.usda", body)
    write_hair_layer(path, grow_hair(spec, body, strands=400), body)
    stage = Usd.Stage.Open(str(path))
    hair = stage.GetPrimAtPath(HAIR_PATH)
    assert (hair.GetAttribute("tailor:style").Get(), hair.GetAttribute("tailor:length").Get(),
            hair.GetAttribute("tailor:facialHair").Get()) == (style, length, facial)
    scalp, beard = stage.GetPrimAtPath(f"{HAIR_PATH}/Scalp"), stage.GetPrimAtPath(f"{HAIR_PATH}/FacialHair")
    assert bool(scalp) == (style != "bald") and bool(beard) == (facial != "none")
    shown = UsdGeom.BasisCurves(scalp or stage.GetPrimAtPath(f"{HAIR_PATH}/Eyebrows")).GetDisplayColorPrimvar().Get()[0]
    expected = HAIR_COLOR_WORDS["red"] if "red" in prompt else HairSpec().color_rgb
    np.testing.assert_allclose(shown, expected, atol=1e-6)
    if facial != "none":  # a full beard hangs below the eyes and reaches under the chin
        points = np.asarray(UsdGeom.BasisCurves(beard).GetPointsAttr().Get())
        eye_y = body.skeleton.rest_world[body.skeleton.joint_names.index("eye_L"), 1, 3]
        assert points[:, 1].max() < eye_y and points[:, 1].min() < body.landmarks["nose"][1] - 0.07
    assert validation_errors(path) == []


def test_previews_draw_the_strands(body, long_hair_on_shirt):
    from tailor_warp.hair.preview import preview_strands
    from tailor_warp.preview import PreviewMesh, render_view

    mesh = [PreviewMesh(body.vertices, body.faces, (0.87, 0.72, 0.62))]
    bald = render_view(mesh, "back", 96, 144, supersample=1)
    haired = render_view(mesh, "back", 96, 144, supersample=1, strands=preview_strands(long_hair_on_shirt))
    dark = np.abs(haired.astype(int) - bald.astype(int)).sum(axis=2) > 60
    rows = np.flatnonzero(dark.any(axis=1))
    assert dark.sum() > 200  # the back of the head and the hair down the back are drawn
    assert rows.min() < 0.2 * len(dark)  # starting at the top of the head


def _numpy_strands(image, depth, camera, strands, thickness):
    """The strand splat written with numpy: every sample, its depth test and lighting, then a z-buffer
    by ``np.minimum.at`` (the reference the Warp kernels are checked against)."""
    from tailor_warp.hair.preview import DEPTH_TOLERANCE_M, SAMPLE_SPACING_PX, _to_linear

    height, width = depth.shape
    to_camera = -camera.direction
    key = -0.45 * camera.right + 0.6 * camera.up + 0.66 * to_camera
    key /= np.linalg.norm(key)
    half = (key + to_camera) / np.linalg.norm(key + to_camera)
    pixels, depths, shades = [], [], []
    for strand in strands:
        p = np.asarray(strand.points, dtype=np.float64)
        a, b = p[:, :-1].reshape(-1, 3), p[:, 1:].reshape(-1, 3)
        along = np.tile(np.arange(p.shape[1] - 1) / (p.shape[1] - 1), p.shape[0])
        n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / camera.pixel_size() / SAMPLE_SPACING_PX).astype(np.int64))
        segment = np.repeat(np.arange(len(a)), n)
        f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        rel = a[segment] + f[:, None] * (b - a)[segment] - camera.position
        col = np.floor(rel @ camera.right / camera.pixel_size() + 0.5 * width).astype(np.int64)
        row = np.floor(0.5 * height - rel @ camera.up / camera.pixel_size()).astype(np.int64)
        z = rel @ camera.direction
        ok = (row >= 0) & (row < height) & (col >= 0) & (col < width)
        ok[ok] = z[ok] <= depth.reshape(-1)[row[ok] * width + col[ok]] + DEPTH_TOLERANCE_M
        t = ((b - a) / np.maximum(np.linalg.norm(b - a, axis=1, keepdims=True), 1e-12))[segment[ok]]
        diffuse = np.sqrt(np.clip(1.0 - (t @ key) ** 2, 0.0, 1.0))
        highlight = np.sqrt(np.clip(1.0 - (t @ half) ** 2, 0.0, 1.0)) ** 60
        shadow = 0.45 + 0.55 * (along[segment[ok]] + f[ok] / (p.shape[1] - 1))
        lit = _to_linear(np.asarray(strand.color))[None, :] * (0.18 + 0.75 * diffuse * shadow)[:, None] + (0.12 * highlight * shadow)[:, None]
        for dr in range(thickness):
            for dc in range(thickness):
                r, c = row[ok] + dr, col[ok] + dc
                inside = (r < height) & (c < width)
                pixels.append(r[inside] * width + c[inside])
                depths.append(z[ok][inside])
                shades.append(lit[inside])
    out = _to_linear(image.astype(np.float64) / 255.0).reshape(-1, 3)
    pixel, z, lit = np.concatenate(pixels), np.concatenate(depths), np.concatenate(shades)
    nearest = np.full(height * width, np.inf)
    np.minimum.at(nearest, pixel, z)
    front = z == nearest[pixel]
    out[pixel[front]] = lit[front]
    srgb = np.where(out <= 0.0031308, out * 12.92, 1.055 * np.clip(out, 0.0, None) ** (1.0 / 2.4) - 0.055)
    return (np.clip(srgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8).reshape(height, width, 3)


@pytest.mark.parametrize("device", ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else []))
@pytest.mark.parametrize("thickness", [1, 2])
def test_strand_splat_matches_a_numpy_z_buffer(thickness, device):
    """Two grooms of random wavy strands, half of the image behind a wall they pass in front of and
    behind: the Warp splat gives the numpy z-buffer's image exactly (on CUDA, up to a pixel in a
    thousand where a fused multiply-add moves a sample across a pixel edge)."""
    from tailor_warp.camera import Camera
    from tailor_warp.hair.preview import PreviewStrands, draw_strands

    rng = np.random.default_rng(11)
    width, height = 120, 90
    camera = Camera(position=np.array([0.0, 0.0, 1.0]), direction=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                    up=np.array([0.0, 1.0, 0.0]), width=width, height=height, ortho_pixel_size=0.005)
    depth = np.full((height, width), np.inf)
    depth[:, : width // 2] = 1.0  # a wall at z = 0: strands in front of it show, those behind do not
    image = rng.integers(0, 256, size=(height, width, 3), dtype=np.uint8)
    grooms = []
    for count, points, color in ((300, 12, (0.3, 0.2, 0.1)), (80, 5, (0.9, 0.8, 0.4))):
        roots = rng.uniform([-0.3, -0.2, -0.1], [0.3, 0.2, 0.1], size=(count, 1, 3))
        steps = rng.normal(0.0, 0.02, size=(count, points, 3)).cumsum(axis=1)
        grooms.append(PreviewStrands(roots + steps, color))
    expected = _numpy_strands(image, depth, camera, grooms, thickness)
    drawn = draw_strands(image, depth, camera, grooms, thickness=thickness, device=device)
    changed = (expected != image).any(axis=2)
    assert changed[:, width // 2:].mean() > 0.2 and changed[:, : width // 2].any()  # drawn, some in front of the wall
    if device == "cpu":
        np.testing.assert_array_equal(drawn, expected)
    else:
        assert (drawn != expected).any(axis=2).mean() <= 1e-3


def test_tailor_hair_regrooms_an_avatar(body, tmp_path):
    import OpenImageIO as oiio

    from tailor_warp.cli import main
    from tailor_warp.garments import build_garment
    from tailor_warp.usd.garment import write_garment_layer
    from tailor_warp.usd.materials import write_albedo

    path = write_avatar(tmp_path / "avatar.usda", body)
    (tmp_path / "report.json").write_text(json.dumps({"prompt": "x"}))
    (tmp_path / "garments" / "textures").mkdir(parents=True)
    (tmp_path / "previews").mkdir()
    # a blue t-shirt painted red: the previews drawn again must show the painted map
    write_albedo(tmp_path / "garments" / "textures" / "tshirt_albedo.jpg", np.tile([0.85, 0.05, 0.05], (8, 8, 1)))
    write_garment_layer(path, build_garment("tshirt", body, edge_length=0.05), color=(0.1, 0.1, 0.9))
    assert main(["hair", str(tmp_path), "--style", "bob", "--color", "#d4a017", "--facial-hair", "goatee"]) == 0
    front = np.asarray(oiio.ImageBuf(str(tmp_path / "previews" / "preview_front.png")).get_pixels(oiio.UINT8)).astype(int)
    red = (front[..., 0] > 120) & (front[..., 1] < 60) & (front[..., 2] < 60)
    blue = (front[..., 2] > 120) & (front[..., 0] < 60) & (front[..., 1] < 60)
    assert red.sum() > 2000 and blue.sum() < 0.05 * red.sum()
    stage = Usd.Stage.Open(str(path))
    hair = stage.GetPrimAtPath(HAIR_PATH)
    assert hair.GetAttribute("tailor:style").Get() == "bob" and hair.GetAttribute("tailor:facialHair").Get() == "goatee"
    assert validation_errors(path) == []
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["hair"]["strands"] > 20_000 and report["hair"]["penetration_mm"] <= 1.0
    assert main(["hair", str(tmp_path), "--color", "#zzzzzz"]) == 2
    assert main(["hair", str(tmp_path), "--color", "teal"]) == 2


def test_hair_spec_round_trips_through_the_layer(body, avatar_with_hair, long_hair_on_shirt):
    from tailor_warp.usd.hair import read_hair

    back = read_hair(avatar_with_hair)
    assert dataclasses.asdict(back.spec) == dataclasses.asdict(long_hair_on_shirt.spec)
    from scipy.spatial import cKDTree
    from test_curves import SPACING_M, dense_curve

    from tailor_warp.usd.curves import tolerance_for

    stage = Usd.Stage.Open(str(avatar_with_hair))
    stored = sum(len(UsdGeom.BasisCurves(p).GetPointsAttr().Get()) for p in stage.GetPrimAtPath(HAIR_PATH).GetChildren())
    assert stored < 0.95 * sum(g.points.shape[0] * g.points.shape[1] for g in long_hair_on_shirt.grooms)
    for ours, theirs in zip(long_hair_on_shirt.grooms, back.grooms):
        assert ours.name == theirs.name and theirs.points.shape == ours.points.shape
        np.testing.assert_array_equal(theirs.points[:, [0, -1]], ours.points[:, [0, -1]])  # roots and tips exact
        np.testing.assert_allclose(theirs.widths, ours.widths, rtol=1e-6)
        # read back on the grown curve: within the simplification tolerance (sampled strands)
        for k in range(0, ours.strands, max(1, ours.strands // 40)):
            grown = dense_curve(ours.points[k].astype(np.float64))
            assert cKDTree(grown).query(theirs.points[k])[0].max() <= tolerance_for(ours.region) + SPACING_M
