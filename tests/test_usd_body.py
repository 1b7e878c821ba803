"""The body's USD layers: USD's own validation, UsdSkel's own skinning, and the read-back."""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdShade, UsdSkel, Vt

from tailor_warp.body import arms_down_pose, build_body, pose_body, pose_skeleton, read_body, write_avatar
from tailor_warp.posing import rest_local
from tailor_warp.spec import BodySpec
from tailor_warp.usd.body import BODY_PATH, REST_ANIMATION_PATH, SKELETON_PATH
from tailor_warp.usd.stage import listed_layers, validation_errors

CONTRASTING = {
    "child": BodySpec(age_years=7),
    "tall_slim_man": BodySpec(phenotypes={"gender": 0.0, "weight": 0.1, "muscle": 0.4}, height_cm=192),
    "short_heavy_woman": BodySpec(phenotypes={"gender": 1.0, "weight": 1.0}, height_cm=152),
    "elderly": BodySpec(phenotypes={"gender": 0.6, "african": 0.9, "caucasian": 0.1, "asian": 0.0}, age_years=82),
}


@pytest.fixture(scope="module")
def avatars(tmp_path_factory):
    root = tmp_path_factory.mktemp("avatars")
    return {name: (body := build_body(spec), write_avatar(root / name, body)) for name, spec in CONTRASTING.items()}


@pytest.mark.parametrize("name", list(CONTRASTING))
def test_avatar_passes_usd_validation(avatars, name):
    _, path = avatars[name]
    assert validation_errors(path) == []
    (body_layer,) = listed_layers(path)
    assert body_layer.suffix == ".usdc"  # crate by default
    assert validation_errors(body_layer) == []  # the layer stands on its own too


def test_avatar_layout_and_metadata(avatars):
    _, path = avatars["child"]
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    root = stage.GetDefaultPrim()
    assert root.GetPath() == "/Avatar" and root.IsA(UsdSkel.Root) and Usd.ModelAPI(root).GetKind() == "component"
    assert list(stage.GetRootLayer().subLayerPaths) == ["./body.usdc"]
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(SKELETON_PATH))
    joints = skel.GetJointsAttr().Get()
    assert UsdSkel.Topology(joints).Validate()[0]
    assert len(skel.GetBindTransformsAttr().Get()) == len(skel.GetRestTransformsAttr().Get()) == len(joints)
    assert not UsdSkel.BindingAPI(skel.GetPrim()).GetAnimationSourceRel()  # a shot binds the animation
    assert stage.GetPrimAtPath(REST_ANIMATION_PATH).IsA(UsdSkel.Animation)  # the rest pose stays available
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(BODY_PATH))
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    assert st.GetInterpolation() == UsdGeom.Tokens.faceVarying and st.GetTypeName() == "texCoord2f[]"
    assert mesh.GetNormalsInterpolation() == UsdGeom.Tokens.vertex
    material, _ = UsdShade.MaterialBindingAPI(mesh.GetPrim()).ComputeBoundMaterial()
    assert material and material.GetSurfaceOutput().HasConnectedSource()
    texture = stage.GetPrimAtPath(material.GetPath().AppendChild("Albedo"))
    file_path = texture.GetAttribute("inputs:file").Get().resolvedPath
    assert file_path and (path.parent / "textures" / "body_albedo.jpg").samefile(file_path)


def test_texture_tone_follows_the_phenotype_blend(avatars):
    import OpenImageIO as oiio

    def mean_rgb(name):
        image = oiio.ImageBuf(str(avatars[name][1].parent / "textures" / "body_albedo.jpg"))
        return np.asarray(image.get_pixels(oiio.FLOAT)).reshape(-1, 3).mean(axis=0)

    darker, lighter = mean_rgb("elderly"), mean_rgb("child")  # mostly african vs the even blend
    assert darker.sum() < lighter.sum() - 0.3


def test_texture_paints_the_eyes(avatars):
    """The texel under the most forward point of each eyeball is the dark pupil, not skin."""
    import OpenImageIO as oiio

    from tailor_warp.joints import dominant_in, subtree

    body, path = avatars["tall_slim_man"]
    pixels = oiio.ImageBuf(str(path.parent / "textures" / "body_albedo.jpg")).get_pixels(oiio.FLOAT)
    size = pixels.shape[0]
    for joint in ("eye_L", "eye_R"):
        eye = np.flatnonzero(dominant_in(body.skin_joints, subtree(body.skeleton, joint)))
        front = eye[np.argmax(body.vertices[eye, 2])]
        face, corner = np.argwhere(body.faces == front)[0]
        u, v = body.uv[body.uv_faces[face, corner]]
        texel = pixels[int((1.0 - v) * size), int(u * size)]
        assert texel.max() < 0.1, texel


def _usd_skinned_points(stage: Usd.Stage) -> np.ndarray:
    """The body's points as UsdSkel's reference skinning computes them at the default time."""
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Avatar"))
    cache.Populate(root, Usd.PrimDefaultPredicate)
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(SKELETON_PATH)))
    skinning_query = cache.GetSkinningQuery(stage.GetPrimAtPath(BODY_PATH))
    transforms = skel_query.ComputeSkinningTransforms(Usd.TimeCode.Default())
    points = UsdGeom.Mesh(stage.GetPrimAtPath(BODY_PATH)).GetPointsAttr().Get()
    assert skinning_query.ComputeSkinnedPoints(transforms, points, Usd.TimeCode.Default())
    return np.array(points, dtype=np.float64)


@pytest.mark.parametrize("name", list(CONTRASTING))
def test_usd_reference_skinning_gives_back_the_rest_pose(avatars, name):
    body, path = avatars[name]
    skinned = _usd_skinned_points(Usd.Stage.Open(str(path)))
    assert np.abs(skinned - body.vertices).max() < 1e-5


def test_bake_skinning_gives_back_the_rest_pose(avatars):
    body, path = avatars["tall_slim_man"]
    stage = Usd.Stage.Open(str(path))
    stage.SetEditTarget(stage.GetSessionLayer())  # bake into memory, not into the files
    assert UsdSkel.BakeSkinning(stage.Traverse())
    points = np.array(UsdGeom.Mesh(stage.GetPrimAtPath(BODY_PATH)).GetPointsAttr().Get(), dtype=np.float64)
    assert np.abs(points - body.vertices).max() < 1e-5


def test_our_skinning_matches_usdskel_in_a_pose(avatars):
    """Author the arms-down pose as a SkelAnimation bound on the SkelRoot and compare UsdSkel's skinning with ours."""
    body, path = avatars["short_heavy_woman"]
    stage = Usd.Stage.Open(str(path))
    stage.SetEditTarget(stage.GetSessionLayer())
    rotations = arms_down_pose(body, 1.0)
    local = rest_local(body.skeleton)  # the animation's transforms, built here apart from define_pose_animation
    local[:, :3, :3] = local[:, :3, :3] @ rotations
    animation = UsdSkel.Animation(stage.GetPrimAtPath(REST_ANIMATION_PATH))
    animation.SetTransforms(Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in local]), Usd.TimeCode.Default())
    UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath("/Avatar")).CreateAnimationSourceRel().SetTargets([animation.GetPath()])
    usd_points = _usd_skinned_points(stage)
    ours = pose_body(body, rotations)
    assert np.abs(ours - body.vertices).max() > 0.1  # the pose really moved the arms
    assert np.abs(usd_points - ours).max() < 1e-4  # float32 points and quaternions in USD
    np.testing.assert_allclose(pose_skeleton(body.skeleton, rotations)[0], body.skeleton.rest_world[0])


def test_read_body_round_trips(avatars):
    body, path = avatars["elderly"]
    back = read_body(path)
    np.testing.assert_allclose(back.vertices, body.vertices, atol=1e-6)
    np.testing.assert_array_equal(back.faces, body.faces)
    np.testing.assert_array_equal(back.uv_faces, body.uv_faces)
    np.testing.assert_allclose(back.uv, body.uv, atol=1e-7)
    np.testing.assert_array_equal(back.skin_joints, body.skin_joints)
    np.testing.assert_allclose(back.skin_weights, body.skin_weights, atol=1e-7)
    assert back.skeleton.joint_names == body.skeleton.joint_names
    np.testing.assert_array_equal(back.skeleton.parents, body.skeleton.parents)
    np.testing.assert_allclose(back.skeleton.rest_world, body.skeleton.rest_world, atol=1e-12)
    assert back.landmarks.keys() == body.landmarks.keys()
    for name, point in body.landmarks.items():
        np.testing.assert_allclose(back.landmarks[name], point, atol=1e-12)
    np.testing.assert_array_equal(back.scalp, body.scalp)
    assert back.measurements == pytest.approx(body.measurements, abs=1e-12)
    assert back.phenotypes == pytest.approx(body.phenotypes, abs=1e-12)
    assert back.spec == body.spec


def test_read_body_of_a_non_avatar_is_an_input_error(tmp_path):
    from tailor_warp.errors import InputFileError
    from tailor_warp.usd.stage import new_layer_stage, save_stage

    with pytest.raises(InputFileError, match="does not exist"):
        read_body(tmp_path / "missing.usda")
    save_stage(new_layer_stage(), tmp_path / "empty.usda")
    with pytest.raises(InputFileError, match="has no body"):
        read_body(tmp_path / "empty.usda")


def test_skinned_layer_stage_roots_a_component_skelroot_bound_to_the_skeleton():
    from pxr import Kind

    from tailor_warp.usd.skinned import skinned_layer_stage

    stage = skinned_layer_stage()
    root = stage.GetPrimAtPath("/Avatar")
    assert root.IsA(UsdSkel.Root)
    assert Usd.ModelAPI(root).GetKind() == Kind.Tokens.component
    assert UsdSkel.BindingAPI(root).GetSkeletonRel().GetTargets() == [SKELETON_PATH]
