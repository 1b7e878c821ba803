"""Several outfits for one body: ``tailor generate ... --outfit NAME`` and the root's ``outfit`` variant set.

The checks read the folder through USD's own API (composition, variant selection, payload loading,
``UsdUtils`` packaging) and compare with the garment layers read on their own; validation is
``pxr.UsdValidation``'s. Quick settings, as in tests/test_pipeline.py.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom

from tailor_warp.cli import main
from tailor_warp.errors import InvalidParameterError
from tailor_warp.outfit import generate_outfit
from tailor_warp.pipeline import GenerateSettings, generate
from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec
from tailor_warp.usd.drape import select_drape
from tailor_warp.usd.garment import ANIMATION, FITTED, GARMENTS_PATH, SETTLED
from tailor_warp.usd.outfit import OUTFIT_VARIANT_SET, check_outfit_name, outfit_names, select_outfit
from tailor_warp.usd.package import write_usdz
from tailor_warp.usd.stage import listed_layers, validation_errors

QUICK = {"fit_iterations": 5, "fit_samples": 2000, "sim_frames": 55, "settle": False, "previews": False, "progress": False}
BODY = BodySpec(phenotypes={"gender": 1.0}, age_years=30)
FIRST = AvatarSpec(prompt="first", body=BODY, garments=[GarmentSpec("upper", "tshirt")])
# a different body on purpose: the outfit must be fitted to the avatar's body, not this one
SUMMER = AvatarSpec(prompt="summer", body=BodySpec(phenotypes={"gender": 0.0}, height_cm=190),
                    garments=[GarmentSpec("lower", "shorts")])


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def avatar(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("outfits")
    settings = GenerateSettings(cache_dir=str(tmp / "cache"), **QUICK)
    out = tmp / "alice"
    generate(FIRST, out, seed=2, settings=settings)
    before = _files(out)
    summary = generate_outfit(SUMMER, out, "summer", seed=2, settings=settings)
    return out, before, summary, settings


def _stage(out: Path, outfit: str | None = None, load=Usd.Stage.LoadAll) -> Usd.Stage:
    stage = Usd.Stage.Open(str(out / "avatar.usda"), load)
    if outfit is not None:
        select_outfit(stage, outfit)
    return stage


def _garments(stage: Usd.Stage) -> dict[str, np.ndarray]:
    return {p.GetName(): np.array(UsdGeom.Mesh(p).GetPointsAttr().Get()) for p in stage.GetPrimAtPath(GARMENTS_PATH).GetChildren()}


def test_the_first_outfit_stays_as_it_was(avatar):
    out, before, _, _ = avatar
    after = _files(out)
    changed = {name for name, data in before.items() if after.get(name) != data}
    assert changed == {"avatar.usda"}  # only the root learns of the variant
    added = set(after) - set(before)
    assert added and all(name.startswith("outfits/summer/") for name in added)
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")], "scratch folders left behind"


def test_the_root_holds_one_variant_per_outfit_and_keeps_the_first_selected(avatar):
    out, _, summary, _ = avatar
    assert outfit_names(out / "avatar.usda") == ["default", "summer"]
    stage = _stage(out)
    variants = stage.GetPrimAtPath(GARMENTS_PATH).GetVariantSet(OUTFIT_VARIANT_SET)
    assert sorted(variants.GetVariantNames()) == ["default", "summer"] and variants.GetVariantSelection() == "default"
    assert set(_garments(stage)) == {"tshirt"}
    summer = _garments(_stage(out, "summer"))
    assert set(summer) == {"shorts"}
    for name, points in summer.items():  # the composed garment is the one its own layer holds
        alone = Usd.Stage.Open(str(out / "outfits" / "summer" / "garments" / f"{name}.usdc"))
        np.testing.assert_array_equal(points, np.array(UsdGeom.Mesh(alone.GetPrimAtPath(f"{GARMENTS_PATH}/{name}")).GetPointsAttr().Get()))
    assert summary["outfit"] == "summer" and summary["avatar"] == str(out / "avatar.usda")


def test_the_outfit_is_fitted_to_the_avatars_body(avatar):
    out, _, _, _ = avatar
    first = json.loads((out / "report.json").read_text())["spec"]["body"]
    outfit = json.loads((out / "outfits" / "summer" / "report.json").read_text())
    assert outfit["spec"]["body"] == first and outfit["spec"]["body"]["height_cm"] != 190
    assert [g["template"] for g in outfit["spec"]["garments"]] == ["shorts"]


@pytest.mark.parametrize("drape", [SETTLED, ANIMATION, FITTED])
@pytest.mark.parametrize("outfit", ["default", "summer"])
def test_every_variant_selection_validates(avatar, outfit, drape):
    out, _, _, _ = avatar
    stage = _stage(out, outfit)
    select_drape(stage, drape)
    assert validation_errors(stage) == []


def test_an_outfits_garment_layer_opens_alone(avatar):
    out, _, _, _ = avatar
    layer = out / "outfits" / "summer" / "garments" / "shorts.usdc"
    stage = Usd.Stage.Open(str(layer))
    assert stage.GetRootLayer().subLayerPaths == ["../../../body.usdc"]  # the avatar's own body layer
    assert stage.GetPrimAtPath("/Avatar/Skeleton").IsValid()
    assert validation_errors(stage) == []


def test_unloaded_avatar_reads_no_garment_of_any_outfit(avatar):
    out, _, _, _ = avatar
    for outfit in ("default", "summer"):
        stage = _stage(out, outfit, Usd.Stage.LoadNone)
        children = stage.GetPrimAtPath(GARMENTS_PATH).GetAllChildren()  # unloaded ones included
        assert len(children) == 1 and not any(p.IsLoaded() for p in children)


def test_the_package_carries_every_outfit(avatar, tmp_path):
    out, _, _, _ = avatar
    usdz = write_usdz(out / "avatar.usda", tmp_path / "alice.usdz")
    names = set(zipfile.ZipFile(usdz).namelist())
    assert {"outfits/summer/garments/shorts.usdc", "outfits/summer/drape.usdc", "garments/tshirt.usdc", "drape.usdc"} <= names
    assert {str(p.relative_to(out)) for p in listed_layers(out / "avatar.usda")} >= {"outfits/summer/garments/shorts.usdc",
                                                                                      "garments/tshirt.usdc"}


def test_a_failed_outfit_leaves_the_avatar_as_it_was(avatar, monkeypatch):
    """Replacing the outfit breaks after the root's variant is written: the old outfit and the root survive."""
    import tailor_warp.usd.outfit

    def planted(*args):
        raise RuntimeError("planted")

    out, _, _, settings = avatar
    before = _files(out)
    monkeypatch.setattr(tailor_warp.usd.outfit, "widen_time_range", planted)
    with pytest.raises(RuntimeError, match="planted"):
        generate_outfit(FIRST, out, "summer", seed=2, settings=settings)
    assert _files(out) == before
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]
    assert not [p for p in (out / "outfits").iterdir() if p.name.startswith(".")]


def test_a_garment_written_later_joins_the_selected_outfit_only(avatar, tmp_path):
    """tailor fit / texture rewrite a garment's payload: on an avatar with outfits it lands in the selected one."""
    import shutil

    from tailor_warp.usd.stage import add_payload

    out, _, _, _ = avatar
    copy = tmp_path / "alice"
    shutil.copytree(out, copy)
    root = copy / "avatar.usda"
    add_payload(root, f"{GARMENTS_PATH}/tshirt", "./garments/tshirt.usdc")  # the selected (first) outfit's own garment again
    layer = Sdf.Layer.FindOrOpen(str(root))
    assert [c.name for c in layer.GetPrimAtPath(GARMENTS_PATH).nameChildren] == []  # nothing outside the variants
    layer.GetPrimAtPath(GARMENTS_PATH).variantSelections[OUTFIT_VARIANT_SET] = "summer"
    layer.Save()
    add_payload(root, f"{GARMENTS_PATH}/tshirt", "./garments/tshirt.usdc")  # written with summer selected: joins summer

    def names(outfit: str) -> set[str]:
        stage = _stage(copy, outfit)
        return {p.GetName() for p in stage.GetPrimAtPath(GARMENTS_PATH).GetChildren()}

    assert names("default") == {"tshirt"} and names("summer") == {"shorts", "tshirt"}


def test_preview_draws_the_outfit_asked_for(avatar, tmp_path):
    import OpenImageIO as oiio

    out, _, _, _ = avatar

    def front(outfit: str) -> np.ndarray:
        assert main(["preview", str(out), "--outfit", outfit, "--width", "64", "--height", "96", "-o", str(tmp_path / outfit)]) == 0
        return np.asarray(oiio.ImageBuf(str(tmp_path / outfit / "preview_front.png")).get_pixels(oiio.UINT8))

    first, summer = front("default"), front("summer")
    rows = np.flatnonzero((first != summer).any(axis=(1, 2)))  # where the drawings differ: the t-shirt and the shorts
    assert rows.size > 0 and rows.min() < 0.45 * first.shape[0]  # the t-shirt's rows (above the hips) differ too
    assert main(["preview", str(out), "--outfit", "winter"]) == 2


def test_a_new_folder_gets_a_first_outfit_of_the_name_given(avatar, tmp_path):
    _, _, _, settings = avatar
    out = tmp_path / "bob"
    generate_outfit(FIRST, out, "casual", seed=2, settings=settings)
    assert outfit_names(out / "avatar.usda") == ["casual"] and (out / "garments" / "tshirt.usdc").is_file()
    generate_outfit(SUMMER, out, "summer", seed=2, settings=settings)
    assert outfit_names(out / "avatar.usda") == ["casual", "summer"]
    assert _stage(out).GetPrimAtPath(GARMENTS_PATH).GetVariantSet(OUTFIT_VARIANT_SET).GetVariantSelection() == "casual"


def test_outfit_names_are_checked_before_any_work(avatar, capsys):
    out, _, _, _ = avatar
    with pytest.raises(InvalidParameterError, match="letters, digits and underscores"):
        check_outfit_name("summer look")
    assert main(["generate", "a man in shorts", "-o", str(out), "--outfit", "default"]) == 2
    assert "first outfit" in capsys.readouterr().err
    assert main(["generate", "a man in shorts", "-o", str(out), "--outfit", "2nd"]) == 2
    with pytest.raises(InvalidParameterError, match="not in this avatar"):
        select_outfit(_stage(out), "winter")
