"""Physics data in the avatar's layers, read back through UsdPhysics' own API and validated by USD."""

from __future__ import annotations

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
