"""simcheck on real avatars: relaxed templates on three Anny bodies are READY; drape.usdc validates
and plays back exactly the simulated frames; the CLI's exit codes.

The garments are built at 2 cm edge length (about 2k particles) and draped 30 frames (0.5 s:
gravity ramps over 15 frames and a relaxed template settles within the rest) to keep the file
near a minute on CPU; the full-resolution 2 s drape of the same three is marked slow.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from tailor_warp.sim import READY, DrapeSettings, simcheck, simcheck_avatar
from tailor_warp.spec import BodySpec

BODIES = {
    "tshirt": BodySpec(),
    "tanktop": BodySpec(phenotypes={"gender": 0.0, "weight": 0.7}),
    "longsleeve": BodySpec(phenotypes={"gender": 1.0, "weight": 0.3}, height_cm=185.0),
}


@pytest.fixture(scope="module")
def outfits():
    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment

    built = {}
    for template, spec in BODIES.items():
        body = build_body(spec)
        built[template] = (body, build_garment(template, body, edge_length=0.02))
    return built


@pytest.mark.slow  # two settle passes and a simcheck: ~40 s idle, minutes on the shared CPU
def test_settled_template_is_at_rest_on_its_pattern(outfits):
    """The delivered garment (re-flattened, settled) re-drapes without moving."""
    from tailor_warp.sim.settle import settle

    body, garment = outfits["tshirt"]
    [settled], report = settle(body, [garment], progress=False)
    assert None not in report.settled_frame and report.garments["tshirt"]["flatten"]["seam_mismatch_max"] < 1e-6
    result = simcheck(body, [settled], progress=False)
    g = result.report.garments[0]
    assert result.report.verdict == READY, result.report.failures()
    assert g.check("strain_p95").value <= 0.02 and g.check("drift_mean").value < 0.002
    assert g.check("body_crossings").value <= 5 and g.check("surface_inside").value <= 0.1


@pytest.mark.slow
@pytest.mark.parametrize("template", list(BODIES))
def test_relaxed_template_is_ready_at_full_resolution(template):
    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment

    body = build_body(BODIES[template])
    result = simcheck(body, [build_garment(template, body)], progress=False)
    assert result.report.verdict == READY, result.report.failures()


@pytest.fixture(scope="module")
def avatar(outfits, tmp_path_factory):
    from tailor_warp.body import write_avatar
    from tailor_warp.usd.garment import write_garment_layer

    body, garment = outfits["tshirt"]
    path = write_avatar(tmp_path_factory.mktemp("avatar"), body)
    write_garment_layer(path, garment)
    return path


def test_drape_layer_validates_and_plays_back_the_frames(avatar):
    from pxr import Sdf, Usd, UsdGeom

    from tailor_warp.usd.drape import DRAPE_TOLERANCE_M, STRAIN_PRIMVAR, select_drape
    from tailor_warp.usd.garment import ANIMATION, read_garments
    from tailor_warp.usd.stage import validation_errors

    short = DrapeSettings(frames=8, gravity_ramp_frames=2, min_full_gravity_frames=2, settle_frames=2, verify_frames=2,
                          stop_when_settled=False)  # playback only: too short to certify anything
    result = simcheck_avatar(avatar, settings=short, progress=False)
    drape = avatar.parent / "drape.usdc"
    assert validation_errors(drape) == [] and validation_errors(avatar) == []
    root = Sdf.Layer.FindOrOpen(str(avatar))
    assert "./drape.usdc" not in root.subLayerPaths  # an optional variant, not an opinion over the delivered garment
    stage = Usd.Stage.Open(str(avatar))
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode(), stage.GetTimeCodesPerSecond()) == (0, 8, 60)
    (name, frames), = result.positions.items()
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"/Avatar/Garments/{name}"))
    assert not mesh.GetPointsAttr().GetTimeSamples()  # the default variant is the settled garment, unanimated
    select_drape(stage, ANIMATION)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"/Avatar/Garments/{name}"))
    samples = mesh.GetPointsAttr().GetTimeSamples()
    assert samples[0] == 0 and samples[-1] == 8 and len(samples) < 9  # thinned
    for t in samples:
        assert np.array_equal(np.asarray(mesh.GetPointsAttr().Get(t)), frames[int(t)])
    for t in range(9):  # what USD plays back at every frame, interpolating between samples, is the drape's frame
        played = np.asarray(mesh.GetPointsAttr().Get(t))
        assert np.linalg.norm(played - frames[t], axis=1).max() <= DRAPE_TOLERANCE_M + 1e-6, t
    assert validation_errors(stage) == []
    assert len(read_garments(avatar)[0].vertices) == frames.shape[1]
    assert not np.array_equal(frames[8], frames[0])  # it did move, so playback shows something
    strain = np.asarray(UsdGeom.PrimvarsAPI(mesh).GetPrimvar(STRAIN_PRIMVAR).Get())
    assert strain.shape == (frames.shape[1],) and np.allclose(strain, result.vertex_strain[name], atol=1e-6)
    report = json.loads((avatar.parent / "report.json").read_text())
    assert report["simcheck"]["verdict"] == result.report.verdict and report["simcheck"]["frames"] == 8


def test_cli_exit_codes(avatar, tmp_path, capsys):
    from tailor_warp.cli import main

    # 4 frames cannot hold 30 at full gravity after the 15-frame ramp: bad input, not a verdict
    assert main(["simcheck", str(avatar), "--json", "--frames", "4", "--no-write"]) == 2
    assert "frames >= 55" in capsys.readouterr().err
    code = main(["simcheck", str(avatar), "--json", "--frames", "55", "--all-frames", "--no-write", "--fabric", "denim"])
    report = json.loads(capsys.readouterr().out)
    assert code == (0 if report["verdict"] == READY else 3)
    assert report["frames"] == 55 and report["settings"]["stop_when_settled"] is False
    assert report["garments"][0]["fabric"] == "denim"
    assert main(["simcheck", str(tmp_path / "missing.usda")]) == 2
    assert main(["simcheck", str(avatar), "--fabric", "tweed"]) == 2
    assert "tweed" in capsys.readouterr().err


def test_not_ready_exit_code_three(outfits, tmp_path, capsys):
    from tailor_warp.body import write_avatar
    from tailor_warp.cli import main
    from tailor_warp.usd.garment import write_garment_layer

    body, garment = outfits["tanktop"]
    path = write_avatar(tmp_path, body)
    write_garment_layer(path, replace(garment, vertices=garment.vertices * np.array([0.85, 1.0, 0.85])))  # 15 % too small
    assert main(["simcheck", str(path), "--frames", "55", "--no-write", "--json"]) == 3
    failures = json.loads(capsys.readouterr().out)["failures"]
    assert any("rest_penetration_depth" in line for line in failures)


def test_the_checks_tell_outside_from_inside_where_the_pseudo_normal_sign_fails():
    """Under the average body's arm (a hoodie vertex of the settle matrix, 2026-12-24) Warp's pseudo-normal
    sign reads a point 9.5 cm outside the body as 9.5 cm inside; simcheck's depth checks must say outside,
    as libigl's winding number does."""
    import igl

    from tailor_warp.body import build_body
    from tailor_warp.kernels import body_mesh, signed_distance
    from tailor_warp.types import Garment

    body = build_body()
    point = np.array([[0.23346934, 1.08034122, 0.03963863]])
    outside, _, _, _ = igl.signed_distance(point, body.vertices, body.faces.astype(np.int64),
                                           sign_type=igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)
    assert outside[0] > 0.09
    assert signed_distance(point, body_mesh(body.vertices, body.faces, device="cpu", sign="normal"))[0] < -0.09  # the failure
    # a 1 cm patch there: its fitted vertices are all outside, so the rest depth check reads 0
    v = point + np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.0, 0.01], [0.01, 0.0, 0.01]])
    f = np.array([[0, 2, 1], [1, 2, 3]])
    patch = Garment("patch", "synthetic_patch", "upper", v, f, np.zeros((1, 2), np.float32), np.zeros_like(f), ["patch"],
                    np.zeros(len(f), np.int32), {}, -np.ones(4, np.int32), np.zeros((4, 1), np.int32), np.ones((4, 1), np.float32))
    report = simcheck(body, [patch], settings=DrapeSettings(frames=55), device="cpu", progress=False).report
    checks = {c.name: c for c in report.garments[0].checks}
    assert checks["rest_penetration_depth"].value == 0.0 and checks["rest_penetration_depth"].passed
