"""The avatar's USD structure as a pipeline uses it: payloads, the drape variants, panel subsets,
purposes, assetInfo, extentsHint, crate layers and garment layers that stand alone.

Every check reads the files through USD's own API (composition, ``UsdGeom.Subset``,
``UsdGeom.BBoxCache``, ``UsdSkel``) and compares with the data the layers were written from;
validation is ``pxr.UsdValidation``'s.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import sys

import igl
import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom, UsdSkel
from scipy.spatial import cKDTree

import tailor_warp
from tailor_warp.body import write_avatar
from tailor_warp.hair import grow_hair, write_hair_layer
from tailor_warp.spec import HairSpec
from tailor_warp.usd.avatar import author_asset_info
from tailor_warp.usd.body import BODY_PATH, LANDMARKS_PATH, PROXY_PATH
from tailor_warp.usd.drape import DRAPE_TOLERANCE_M, select_drape, write_drape_layer
from tailor_warp.usd.garment import (
    ANIMATION,
    DRAPE_VARIANT_SET,
    FITTED,
    PANEL_FAMILY,
    SETTLED,
    garment_path,
    read_garments,
    write_garment_layer,
)
from tailor_warp.usd.hair import HAIR_PATH
from tailor_warp.usd.stage import listed_layers, validation_errors

FPS = 60.0
FRAMES = 13  # 0.2 s of a fall: accelerating, so linear interpolation needs some frames between the ends
SPEC = {"prompt": "a test", "garments": ["tshirt"]}


@pytest.fixture(scope="module")
def avatar(tmp_path_factory, default_tshirt):
    body, shirt = default_tshirt
    shirt = dataclasses.replace(shirt, fitted_vertices=shirt.vertices * np.array([1.02, 1.0, 1.02]))
    path = write_avatar(tmp_path_factory.mktemp("variants") / "avatar", body)
    write_garment_layer(path, shirt)
    hair = grow_hair(HairSpec(), body, strands=300)
    write_hair_layer(path, hair, body)
    fall = 0.5 * 0.25 * 9.81 * (np.arange(FRAMES) / FPS) ** 2  # a quarter of g, as early in the gravity ramp
    frames = shirt.vertices[None] + fall[:, None, None] * np.array([0.0, -1.0, 0.0])
    write_drape_layer(path, {shirt.name: frames}, {}, FPS)
    author_asset_info(path, "alice", "a test", SPEC)
    return body, shirt, hair, frames, path


def _layer_of(path, stem):
    (layer,) = [p for p in listed_layers(path) if p.stem == stem]
    return layer


def test_layers_are_crate_and_the_root_is_text(avatar):
    *_, path = avatar
    assert Sdf.Layer.FindOrOpen(str(path)).GetFileFormat().formatId == "usda"
    layers = listed_layers(path)
    assert {p.stem for p in layers} == {"body", "tshirt", "hair"}
    for layer in [*layers, path.parent / "drape.usdc"]:
        assert Sdf.Layer.FindOrOpen(str(layer)).GetFileFormat().formatId == "usdc", layer


def test_a_text_avatar_keeps_text_layers(tmp_path, default_tshirt):
    body, shirt = default_tshirt
    path = write_avatar(tmp_path / "text", body, "usda")
    layer = write_garment_layer(path, shirt)
    assert layer.suffix == ".usda" and Sdf.Layer.FindOrOpen(str(layer)).GetFileFormat().formatId == "usda"
    assert {p.suffix for p in listed_layers(path)} == {".usda"}
    assert validation_errors(path) == []


def test_load_none_opens_the_avatar_without_reading_garments_or_hair(avatar):
    *_, path = avatar
    # a fresh process, so no layer is already open in USD's registry
    script = (
        "import sys; from pxr import Sdf, Usd\n"
        "stage = Usd.Stage.Open(sys.argv[1], Usd.Stage.LoadNone)\n"
        "g = stage.GetPrimAtPath(sys.argv[2])\n"
        "print(g.IsLoaded(), g.GetAttribute('points').HasValue(), stage.GetPrimAtPath(sys.argv[3]).IsLoaded(),"
        " Sdf.Layer.Find(sys.argv[4]) is None, Sdf.Layer.Find(sys.argv[5]) is None,"
        " stage.GetPrimAtPath(sys.argv[6]).GetAttribute('points').HasValue())\n"
    )
    args = [str(path), garment_path("tshirt"), HAIR_PATH, str(_layer_of(path, "tshirt")), str(_layer_of(path, "hair")), BODY_PATH]
    out = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "False", "True", "True", "True"]  # garment and hair unread, the body there
    stage = Usd.Stage.Open(str(path), Usd.Stage.LoadAll)
    assert stage.GetPrimAtPath(garment_path("tshirt")).IsLoaded() and stage.GetPrimAtPath(HAIR_PATH).IsLoaded()
    assert validation_errors(stage) == []


@pytest.mark.parametrize("variant", [SETTLED, FITTED, ANIMATION])
def test_every_drape_variant_validates_and_holds_its_shape(avatar, variant):
    _, shirt, _, frames, path = avatar
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath(garment_path(shirt.name))
    variants = prim.GetVariantSet(DRAPE_VARIANT_SET)
    assert variants.GetVariantSelection() == SETTLED  # the delivered garment by default
    assert set(variants.GetVariantNames()) == {SETTLED, FITTED, ANIMATION}
    select_drape(stage, variant)
    points = UsdGeom.Mesh(stage.GetPrimAtPath(garment_path(shirt.name))).GetPointsAttr()
    if variant == ANIMATION:
        samples = points.GetTimeSamples()
        assert samples[0] == 0 and samples[-1] == FRAMES - 1 and 2 < len(samples) < FRAMES  # thinned, not to the ends
        for t in samples:
            np.testing.assert_allclose(points.Get(t), frames[int(t)], atol=1e-6)
        for t in range(FRAMES):  # USD's interpolation between the kept samples plays every frame back
            assert np.linalg.norm(np.asarray(points.Get(t)) - frames[t], axis=1).max() <= DRAPE_TOLERANCE_M + 1e-6
    else:
        assert not points.GetTimeSamples()
        expected = shirt.vertices if variant == SETTLED else shirt.fitted_vertices
        np.testing.assert_allclose(points.Get(), expected, atol=1e-6)
    assert validation_errors(stage) == []


def test_panels_are_a_partition_of_face_subsets_read_back(avatar):
    _, shirt, *_, path = avatar
    stage = Usd.Stage.Open(str(path))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(garment_path(shirt.name)))
    subsets = UsdGeom.Subset.GetGeomSubsets(mesh, UsdGeom.Tokens.face, PANEL_FAMILY)
    assert len(subsets) == len(shirt.panels)
    valid, reason = UsdGeom.Subset.ValidateFamily(mesh, UsdGeom.Tokens.face, PANEL_FAMILY)
    assert valid, reason
    assert UsdGeom.Subset.GetFamilyType(mesh, PANEL_FAMILY) == UsdGeom.Tokens.partition
    for p, subset in enumerate(subsets):
        np.testing.assert_array_equal(np.sort(subset.GetIndicesAttr().Get()), np.flatnonzero(shirt.panel_of_face == p))
    (back,) = read_garments(path)
    np.testing.assert_array_equal(back.panel_of_face, shirt.panel_of_face)
    np.testing.assert_allclose(back.fitted_vertices, shirt.fitted_vertices, atol=1e-6)


def test_asset_info_names_the_avatar_version_prompt_and_spec(avatar):
    *_, path = avatar
    stage = Usd.Stage.Open(str(path))
    info = Usd.ModelAPI(stage.GetPrimAtPath("/Avatar")).GetAssetInfo()
    assert info["name"] == "alice" and info["version"] == tailor_warp.__version__ and info["prompt"] == "a test"
    assert info["specHash"] == hashlib.sha256(json.dumps(SPEC, sort_keys=True).encode()).hexdigest()


def test_extents_hint_bounds_body_garments_and_hair(avatar):
    body, shirt, hair, _, path = avatar
    stage = Usd.Stage.Open(str(path))
    hint = np.asarray(UsdGeom.ModelAPI(stage.GetPrimAtPath("/Avatar")).GetExtentsHintAttr().Get()).reshape(-1, 2, 3)
    assert len(hint) == 4  # default, render, proxy, guide
    points = np.concatenate([body.vertices, shirt.vertices, *[g.points.reshape(-1, 3) for g in hair.grooms]])
    lo, hi = hint[:, 0].min(axis=0), hint[:, 1].max(axis=0)
    # UsdSkel bounds a SkelRoot conservatively (joint positions padded by the farthest skinned point), so the
    # hint holds every point of body, garment and hair, with a margin of at most a bone's reach
    assert (lo <= points.min(axis=0)).all() and (hi >= points.max(axis=0)).all()
    assert (points.min(axis=0) - lo).max() < 0.3 and (hi - points.max(axis=0)).max() < 0.3


def test_proxy_body_and_guides_carry_their_purposes(avatar):
    body, *_, path = avatar
    stage = Usd.Stage.Open(str(path))
    full, proxy = UsdGeom.Mesh(stage.GetPrimAtPath(BODY_PATH)), UsdGeom.Mesh(stage.GetPrimAtPath(PROXY_PATH))
    assert full.GetPurposeAttr().Get() == UsdGeom.Tokens.render and proxy.GetPurposeAttr().Get() == UsdGeom.Tokens.proxy
    assert full.GetProxyPrimRel().GetTargets() == [proxy.GetPath()]
    faces = np.asarray(proxy.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    assert 2000 <= len(faces) <= 5000
    vertices = np.asarray(proxy.GetPointsAttr().Get(), dtype=np.float64)
    distance, *_ = igl.point_mesh_squared_distance(vertices, body.vertices, body.faces.astype(np.int64))
    assert np.sqrt(distance).max() < 1e-5  # on the body's skin
    nearest = cKDTree(body.vertices).query(vertices)[1]
    binding = UsdSkel.BindingAPI(proxy.GetPrim())
    k = binding.GetJointIndicesPrimvar().GetElementSize()
    np.testing.assert_array_equal(np.asarray(binding.GetJointIndicesPrimvar().Get()).reshape(-1, k), body.skin_joints[nearest])
    landmarks = UsdGeom.Points(stage.GetPrimAtPath(LANDMARKS_PATH))
    assert landmarks.GetPurposeAttr().Get() == UsdGeom.Tokens.guide
    np.testing.assert_allclose(landmarks.GetPointsAttr().Get(), np.array(list(body.landmarks.values())), atol=1e-6)
    assert stage.GetPrimAtPath("/Avatar/Looks").GetTypeName() == "Scope"


@pytest.mark.parametrize("stem", ["tshirt", "hair"])
def test_each_payload_layer_opens_alone_with_every_target_resolved(avatar, stem):
    *_, path = avatar
    stage = Usd.Stage.Open(str(_layer_of(path, stem)))
    assert validation_errors(stage) == []
    dangling = [(rel.GetPath(), target) for prim in stage.Traverse() for rel in prim.GetRelationships()
                for target in rel.GetForwardedTargets() if not stage.GetObjectAtPath(target)]
    assert dangling == []
    root = UsdSkel.Root(stage.GetPrimAtPath("/Avatar"))
    cache = UsdSkel.Cache()
    assert cache.Populate(root, Usd.PrimDefaultPredicate)
    (binding,) = cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate)
    skinned = {str(q.GetPrim().GetPath()) for q in binding.GetSkinningTargets()}
    assert (garment_path("tshirt") in skinned) if stem == "tshirt" else any(p.startswith(HAIR_PATH) for p in skinned)
