"""generate(): the layered avatar folder, the stage cache, and nothing lost on failure.

These runs use few fit iterations, the fewest sim frames a verdict accepts and no settle, to stay
quick; whether the full default settings give READY garments is the slow test at the end (and
`tailor bench generate`).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import shutil

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom

from tailor_warp.cli import main
from tailor_warp.errors import InvalidParameterError, TailorError
from tailor_warp.pipeline import GenerateSettings, generate
from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec
from tailor_warp.usd.stage import listed_layers, validation_errors

QUICK = {"fit_iterations": 5, "fit_samples": 2000, "sim_frames": 55, "settle": False, "previews": False, "progress": False}


def _outfit(trousers_fit: dict | None = None) -> AvatarSpec:
    return AvatarSpec(
        prompt="test outfit",
        body=BodySpec(phenotypes={"gender": 0.0}, age_years=35),
        garments=[
            GarmentSpec("upper", "tshirt", colors_rgb=[(0.8, 0.1, 0.1)]),
            GarmentSpec("lower", "trousers", colors_rgb=[(0.1, 0.2, 0.7)], fit=trousers_fit or {}),
        ],
    )


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def first(tmp_path_factory, cache_dir):
    out = tmp_path_factory.mktemp("avatars") / "first"
    summary = generate(_outfit(), out, seed=3, settings=GenerateSettings(cache_dir=str(cache_dir), **QUICK))
    return out, summary


def test_layout_follows_the_design(first):
    out, summary = first
    for rel in ("avatar.usda", "body.usdc", "drape.usdc", "hair.usdc", "garments/tshirt.usdc", "garments/trousers.usdc",
                "garments/textures/tshirt_albedo.jpg", "garments/textures/trousers_normal.png",
                "textures/body_albedo.jpg", "report.json"):
        assert (out / rel).is_file(), rel
    assert summary["avatar"] == str(out / "avatar.usda")
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")], "scratch folders left behind"


def test_stage_validates_and_composes_every_layer_under_avatar(first):
    out, _ = first
    assert validation_errors(out / "avatar.usda") == []
    root = Sdf.Layer.FindOrOpen(str(out / "avatar.usda"))
    assert list(root.subLayerPaths) == ["./body.usdc"]  # garments and hair are payloads, the drape their variant
    assert {os.path.basename(p) for p in listed_layers(out / "avatar.usda")} == {"body.usdc", "tshirt.usdc", "trousers.usdc",
                                                                               "hair.usdc"}
    stage = Usd.Stage.Open(str(out / "avatar.usda"))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    for path in ("/Avatar/Skeleton", "/Avatar/Body", "/Avatar/Garments/tshirt", "/Avatar/Garments/trousers", "/Avatar/Hair"):
        assert stage.GetPrimAtPath(path).IsValid(), path


def test_report_holds_spec_timings_metrics_and_versions(first):
    out, summary = first
    report = json.loads((out / "report.json").read_text())
    assert report == json.loads(json.dumps(summary))
    assert AvatarSpec.from_dict(report["spec"]).garments[1].template == "trousers"
    assert set(report["seconds"]) >= {"parse", "body", "garments", "fit", "layering", "texture", "simcheck", "hair", "usd"}
    assert report["layering"][0]["outer"] == "tshirt" and report["layering"][0]["min_clearance"] > 0
    assert set(report["fit"]) == {"tshirt", "trousers"}
    assert report["simcheck"]["verdict"] in ("READY", "NOT READY")
    assert report["ready"] == (report["simcheck"]["verdict"] == "READY")
    assert report["seed"] == 3 and report["versions"]["warp-lang"]


def test_changing_one_garment_reuses_the_body_and_the_other_garment(first, cache_dir, tmp_path):
    _out, _ = first
    summary = generate(_outfit({"ease": "loose"}), tmp_path / "second", seed=3,
                       settings=GenerateSettings(cache_dir=str(cache_dir), **QUICK))
    cached = summary["cached"]
    assert cached["body"] and cached["garments:tshirt"] and cached["fit:tshirt"]
    assert not cached["fit:trousers"] and not cached["simcheck"]


def test_force_recomputes_every_stage(first, cache_dir, tmp_path):
    settings = GenerateSettings(cache_dir=str(cache_dir), force=True, **QUICK)
    summary = generate(dataclasses.replace(_outfit(), garments=_outfit().garments[:1]), tmp_path / "forced", seed=3,
                       settings=settings)
    assert not any(summary["cached"].values())


def test_helper_processes_make_the_avatar_one_process_makes(first, cache_dir, tmp_path):
    """jobs=2: the trousers' fit and simcheck's drape run in a spawned helper while this process
    fits the t-shirt and writes the layers; fitted points and every check value are the ones the
    single-process run of the same outfit computed."""
    _out, alone = first
    helped = tmp_path / "cache"
    shutil.copytree(cache_dir / "body", helped / "body")  # the body is not what runs in a helper
    summary = generate(_outfit(), tmp_path / "helped", seed=3, settings=GenerateSettings(cache_dir=str(helped), jobs=2, **QUICK))
    assert not any(summary["cached"][k] for k in ("fit:tshirt", "fit:trousers", "simcheck"))  # computed here, not served
    entries = sorted((helped / "fit").iterdir())
    assert len(entries) == 2
    for entry in entries:
        (mine, _), (theirs, _) = (pickle.loads((folder / entry.name / "result.pickle").read_bytes())
                                  for folder in (helped / "fit", cache_dir / "fit"))
        np.testing.assert_allclose(mine.vertices, theirs.vertices, atol=1e-6)

    def values(report):
        return {(g["name"], c["name"]): c["value"] for g in report["simcheck"]["garments"] for c in g["checks"]}

    assert values(summary).keys() == values(alone).keys()
    for name, value in values(alone).items():
        assert values(summary)[name] == pytest.approx(value, rel=1e-5, abs=1e-9), name
    assert summary["ready"] == alone["ready"] and summary["seconds"]["simcheck"] > 0


def test_jobs_out_of_range_are_bad_input_before_any_stage(tmp_path):
    with pytest.raises(InvalidParameterError, match=r"jobs=0.0 is out of range: expected a number in \[1, 64\]"):
        generate(_outfit(), tmp_path / "x", settings=GenerateSettings(cache_dir=str(tmp_path / "cache"), jobs=0, **QUICK))
    assert not (tmp_path / "cache").exists() and not (tmp_path / "x").exists()


def test_failed_run_leaves_the_earlier_avatar_untouched(first, cache_dir):
    out, _ = first
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    bad = AvatarSpec(garments=[GarmentSpec("upper", "no_such_template")])
    with pytest.raises(TailorError, match="no_such_template"):
        generate(bad, out, settings=GenerateSettings(cache_dir=str(cache_dir), **QUICK))
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]


def test_cli_empty_prompt_is_bad_input(capsys, tmp_path):
    assert main(["generate", "", "-o", str(tmp_path / "x")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_cli_diffusers_textures_without_a_model_are_bad_input_before_any_stage(capsys, tmp_path):
    assert main(["generate", "a man in a red t-shirt", "-o", str(tmp_path / "x"), "--texture-backend", "diffusers"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--texture-model" in err[0]
    assert not (tmp_path / "x").exists()


def test_on_cuda_the_garments_the_cache_lacks_are_fitted_together_once(tmp_path, monkeypatch):
    """_fit_entries' bookkeeping, with fit_garments stubbed (no GPU here): of three garments, the one
    the cache holds is served from it; the other two go to one fit_garments call, in order, and
    each entry takes its own garment's result."""
    import types

    import tailor_warp.fit
    from tailor_warp import pipeline

    calls = []

    def fit_garments(items, body, settings, progress):
        calls.append([garment for garment, _, _ in items])
        return [(f"fitted {garment}", types.SimpleNamespace(to_dict=lambda g=garment: {"of": g})) for garment, _, _ in items]

    monkeypatch.setattr(tailor_warp.fit, "fit_garments", fit_garments)
    specs = [GarmentSpec(category="upper", template=t) for t in ("tshirt", "hoodie", "tanktop")]
    keys = [{"garment": i} for i in range(3)]
    settings = GenerateSettings(progress=False)
    pipeline._cached(tmp_path, "fit:hoodie", keys[1], lambda: ("from the cache", {}), settings, {})
    helpers = pipeline._Helpers(settings)
    cuda = types.SimpleNamespace(device="cuda:0")
    entries = pipeline._fit_entries(tmp_path, specs, ["shirt", "hoodie", "top"], None, keys, cuda, settings, helpers)
    hits: dict[str, bool] = {}
    assert helpers.cached_all(tmp_path, entries, settings, hits) == [
        ("fitted shirt", {"of": "shirt"}), ("from the cache", {}), ("fitted top", {"of": "top"})]
    assert calls == [["shirt", "top"]]
    assert hits == {"fit:tshirt": False, "fit:hoodie": True, "fit:tanktop": False}
    # one by one (or on the CPU), every entry computes its own fit
    for plain, device in ((dataclasses.replace(settings, fit_together=False), cuda), (settings, types.SimpleNamespace(device="cpu"))):
        entries = pipeline._fit_entries(tmp_path, specs, ["shirt", "hoodie", "top"], None, keys, device, plain, helpers)
        assert all(compute.func is pipeline._fitted for _, _, compute in entries)
