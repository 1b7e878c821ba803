"""Shared USD helpers: metadata that validates, atomic saves, sublayer bookkeeping."""

from __future__ import annotations

import pytest
from pxr import Kind, Sdf, Usd, UsdGeom

from tailor_warp.errors import InputFileError
from tailor_warp.usd.stage import AVATAR_PATH, add_sublayer, new_layer_stage, open_stage, save_stage, validation_errors


def _avatar_layer(tmp_path, name):
    stage = new_layer_stage()
    prim = UsdGeom.Xform.Define(stage, AVATAR_PATH).GetPrim()
    Usd.ModelAPI(prim).SetKind(Kind.Tokens.component)
    return save_stage(stage, tmp_path / name)


def test_new_layer_stage_has_metadata_that_validates(tmp_path):
    path = _avatar_layer(tmp_path, "a.usda")
    stage = open_stage(path)
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetDefaultPrim().GetPath() == Sdf.Path(AVATAR_PATH)
    assert validation_errors(stage) == []


def test_validation_reports_missing_metadata():
    errors = validation_errors(Usd.Stage.CreateInMemory())
    assert any("upAxis" in e for e in errors)
    assert any("metersPerUnit" in e for e in errors)


def test_add_sublayer_is_idempotent_and_orders_strongest_first(tmp_path):
    root = _avatar_layer(tmp_path, "avatar.usda")
    for name in ("body.usda", "drape.usda"):
        _avatar_layer(tmp_path, name)
    add_sublayer(root, "body.usda")
    add_sublayer(root, "body.usda")
    add_sublayer(root, "drape.usda", strongest=True)
    assert list(Sdf.Layer.OpenAsAnonymous(str(root)).subLayerPaths) == ["drape.usda", "body.usda"]
    assert validation_errors(root) == []


def test_open_stage_names_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        open_stage(tmp_path / "missing.usda")
