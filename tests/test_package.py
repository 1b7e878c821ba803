"""``tailor package``: the avatar as one usdz that USD's own validators pass, every variant included."""

from __future__ import annotations

import dataclasses
import zipfile

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from tailor_warp.body import write_avatar
from tailor_warp.cli import main
from tailor_warp.usd.drape import select_drape, write_drape_layer
from tailor_warp.usd.garment import ANIMATION, FITTED, SETTLED, garment_path, write_garment_layer
from tailor_warp.usd.stage import listed_layers, validation_errors


@pytest.fixture(scope="module")
def avatar(tmp_path_factory, default_tshirt):
    body, shirt = default_tshirt
    shirt = dataclasses.replace(shirt, fitted_vertices=shirt.vertices + [0.0, 0.01, 0.0])
    path = write_avatar(tmp_path_factory.mktemp("package") / "avatar", body)
    write_garment_layer(path, shirt)
    write_drape_layer(path, {shirt.name: np.stack([shirt.vertices, shirt.vertices - [0.0, 0.02, 0.0]])}, {}, 30.0)
    return shirt, path


def test_package_holds_every_layer_and_texture_and_validates(avatar, tmp_path):
    shirt, path = avatar
    out = tmp_path / "alice.usdz"
    assert main(["package", str(path.parent), "-o", str(out)]) == 0
    names = zipfile.ZipFile(out).namelist()
    assert names[0] == "avatar.usda"  # the root layer comes first, as usdz requires
    expected = {str(p.relative_to(path.parent)) for p in listed_layers(path)} | {"drape.usdc"}
    expected |= {str(p.relative_to(path.parent)) for p in path.parent.rglob("*.png")}
    assert expected <= set(names)
    assert validation_errors(out) == []
    for variant in (SETTLED, FITTED, ANIMATION):
        stage = Usd.Stage.Open(str(out))
        select_drape(stage, variant)
        assert validation_errors(stage) == [], variant
        points = UsdGeom.Mesh(stage.GetPrimAtPath(garment_path(shirt.name))).GetPointsAttr()
        shown = points.Get(1.0) if variant == ANIMATION else points.Get()
        expected_points = {SETTLED: shirt.vertices, FITTED: shirt.fitted_vertices,
                           ANIMATION: shirt.vertices - [0.0, 0.02, 0.0]}[variant]
        np.testing.assert_allclose(shown, expected_points, atol=1e-6)


def test_package_bad_input_exits_2(avatar, tmp_path, capsys):
    _, path = avatar
    assert main(["package", str(path), "-o", str(tmp_path / "alice.zip")]) == 2
    assert ".usdz" in capsys.readouterr().err
    assert main(["package", str(tmp_path / "missing"), "-o", str(tmp_path / "a.usdz")]) == 2
    assert not list(tmp_path.glob("*.usdz"))
