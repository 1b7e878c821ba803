"""Physics data in the avatar's layers, read back through UsdPhysics' own API and validated by USD."""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdPhysics

from tailor_warp.body import write_avatar
from tailor_warp.sim.fabrics import fabric_named
from tailor_warp.usd.body import BODY_PATH
from tailor_warp.usd.garment import GARMENTS_PATH, garment_id, write_garment_layer
from tailor_warp.usd.stage import listed_layers, validation_errors

# The presets' values restated from the fabric literature quoted in tailor_warp/sim/fabrics.py (shirting cotton:
# 140 g/m^2, KES bending rigidity B ~ 0.1 gf cm^2/cm = 9.8e-6 N m, shear rigidity ~ 1.5 gf/(cm deg) = 84 N/m per
# radian, caliper 0.3 mm), not read from the code under test.
COTTON_SI = {"arealDensity": 0.14, "bendStiffness": 1.0e-5, "shearStiffness": 85.0, "thickness": 0.3e-3}


@pytest.fixture(scope="module")
def avatar(tmp_path_factory, default_tshirt):
    body, shirt = default_tshirt
    path = write_avatar(tmp_path_factory.mktemp("physics") / "avatar", body)
    write_garment_layer(path, shirt, fabric=fabric_named(shirt.fabric))
    return shirt, path


def test_every_layer_states_kilograms_per_unit(avatar):
    _, path = avatar
    layers = [path, *listed_layers(path)]
    assert len(layers) == 3
    for layer in layers:
        stage = Usd.Stage.Open(str(layer))
        assert UsdPhysics.StageHasAuthoredKilogramsPerUnit(stage), layer
        assert UsdPhysics.GetStageKilogramsPerUnit(stage) == 1.0, layer
        assert validation_errors(stage) == [], layer


def test_the_body_is_a_triangle_mesh_collider(avatar):
    _, path = avatar
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath(BODY_PATH)
    assert prim.HasAPI(UsdPhysics.CollisionAPI) and prim.HasAPI(UsdPhysics.MeshCollisionAPI)
    assert UsdPhysics.CollisionAPI(prim).GetCollisionEnabledAttr().Get()  # the schema's default: enabled
    approximation = UsdPhysics.MeshCollisionAPI(prim).GetApproximationAttr()
    assert approximation.HasAuthoredValue() and approximation.Get() == UsdPhysics.Tokens.none


def test_the_garment_carries_its_fabric_in_si_units(avatar):
    shirt, path = avatar
    assert shirt.fabric == "cotton"
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(shirt.name)}")
    for name, value in COTTON_SI.items():
        attribute = prim.GetAttribute(f"tailor:physics:{name}")
        assert attribute.GetTypeName() == Sdf.ValueTypeNames.Double
        assert attribute.Get() == pytest.approx(value, rel=0.02), name
        assert "[" in attribute.GetDocumentation(), name  # documented with its unit
    for name in ("stretchStiffness", "damping", "friction"):
        assert prim.GetAttribute(f"tailor:physics:{name}").Get() > 0, name
    assert 0.2 <= prim.GetAttribute("tailor:physics:friction").Get() <= 0.6  # textile on skin
    assert prim.HasAPI(UsdPhysics.MassAPI)
    # UsdPhysics' density is per volume: 140 g/m^2 spread over a 0.3 mm sheet
    assert UsdPhysics.MassAPI(prim).GetDensityAttr().Get() == pytest.approx(0.14 / 0.3e-3, rel=0.02)


def test_a_waistband_is_named_with_its_interfacing_and_a_top_has_none(tmp_path, avatar, default_tshirt):
    from pxr import UsdGeom

    from tailor_warp.garments import build_garment

    shirt, path = avatar
    body = default_tshirt[0]
    shirt_mesh = UsdGeom.Mesh(Usd.Stage.Open(str(path)).GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(shirt.name)}"))
    assert UsdGeom.Subset.GetGeomSubsets(shirt_mesh, UsdGeom.Tokens.face, "tailor:interfacing") == []
    skirt = build_garment("skirt_aline", body, device="cpu")
    skirt_path = write_avatar(tmp_path / "avatar", body)
    write_garment_layer(skirt_path, skirt, fabric=fabric_named("chiffon"))
    stage = Usd.Stage.Open(str(skirt_path))
    assert validation_errors(stage) == []
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"{GARMENTS_PATH}/{garment_id(skirt.name)}"))
    [band] = UsdGeom.Subset.GetGeomSubsets(mesh, UsdGeom.Tokens.face, "tailor:interfacing")
    faces = np.asarray(band.GetIndicesAttr().Get())
    # the band's faces are the skirt's top: each within 4 cm of the waist edge's height, and all round it
    centre = np.asarray(skirt.vertices)[np.asarray(skirt.faces)[faces]].mean(axis=1)
    waist_y = np.asarray(skirt.vertices)[np.concatenate(skirt.boundaries["waist"]), 1].mean()
    assert (np.abs(centre[:, 1] - waist_y) < 0.04).all()
    angle = np.degrees(np.arctan2(centre[:, 0], centre[:, 2]))
    assert np.histogram(angle, bins=36, range=(-180, 180))[0].min() > 0
    # chiffon (1.5e3 N/m) under a woven interfacing of 2e4 N/m
    assert band.GetPrim().GetAttribute("tailor:physics:stretchStiffness").Get() == pytest.approx(2.0e4)
