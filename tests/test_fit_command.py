"""``tailor fit``: a real avatar on disk, a real template, the layer and report.json it writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tailor_warp.cli import main


@pytest.fixture(scope="module")
def avatar(tmp_path_factory):
    from tailor_warp.body import build_body, write_avatar

    return write_avatar(tmp_path_factory.mktemp("avatar"), build_body())


def test_a_failed_fit_is_written_beside_the_avatar_and_keeps_its_earlier_layer(avatar, capsys):
    """A fit that passes is the avatar's layer; ten iterations cannot reach the targets, so the refit
    exits 3 with one line per failed measure and is written beside the avatar as
    ``garments/tshirt.failed.usdc``, which report.json's ``fit.tshirt`` names, while the avatar
    keeps the earlier garment."""
    from tailor_warp.usd.garment import read_garments
    from tailor_warp.usd.stage import validation_errors

    base = ["fit", "--avatar", str(avatar), "--template", "tshirt", "--samples", "2000", "--no-settle"]
    assert main([*base, "--iters", "0"]) == 0  # the graded template, unfitted, clears the body
    (earlier,) = read_garments(avatar)
    layer = avatar.parent / "garments" / "tshirt.usdc"
    before = layer.read_bytes()
    report_path = avatar.parent / "report.json"
    passed = json.loads(report_path.read_text())["fit"]["tshirt"]
    assert passed["passed"] is True and passed["iterations"] == 0

    # targets the pattern is not cut to (tailor fit cuts it to length and sleeve words, as generate does)
    spec = json.dumps({"fit": {"hem_above_floor_cm": 70, "sleeve_delta_cm": 8}})
    assert main([*base, "--iters", "10", "--spec", spec]) == 3
    *failed, where = capsys.readouterr().err.strip().splitlines()
    assert failed and all(line.startswith("tailor fit: tshirt failed: ") for line in failed)
    assert where.endswith("tshirt.failed.usdc, not into the avatar")
    assert layer.read_bytes() == before  # the earlier layer, byte for byte
    failure = json.loads(report_path.read_text())["fit"]["tshirt"]
    assert failure["iterations"] == 10 and {t["kind"] for t in failure["targets"]} == {"hem_height", "sleeve_end"}
    assert failure["passed"] is False and len(failure["failures"]) == len(failed)
    (garment,) = read_garments(avatar)
    np.testing.assert_array_equal(garment.vertices, earlier.vertices)
    (beside,) = read_garments(failure["layer"])
    assert failure["layer"].endswith("tshirt.failed.usdc") and validation_errors(failure["layer"]) == [] and len(beside.faces) == failure["faces"]
    assert not np.allclose(beside.vertices, earlier.vertices) and np.isfinite(beside.vertices).all()
    assert validation_errors(avatar) == []


def test_the_template_is_cut_to_the_spec_words_before_the_fit(tmp_path):
    """Unfitted (0 iterations), a t-shirt asked for elbow sleeves already has them: ``tailor fit`` cuts
    the pattern to the spec's length and sleeve words, as generate does, and the fit only corrects the
    rest (the manifest's t-shirt has short sleeves, 10 cm and more above the elbow)."""
    from tailor_warp.body import build_body, write_avatar

    avatar = write_avatar(tmp_path, build_body())
    spec = json.dumps({"fit": {"length": "hip", "sleeve": "elbow"}})
    args = ["fit", "--avatar", str(avatar), "--template", "tshirt", "--samples", "2000", "--no-settle", "--iters", "0", "--spec", spec]
    assert main(args) == 0
    fit = json.loads((avatar.parent / "report.json").read_text())["fit"]["tshirt"]
    assert {t["kind"] for t in fit["targets"]} == {"hem_height", "sleeve_end"} and fit["passed"] is True


@pytest.mark.parametrize("extra, message", [
    (["--template", "no_such_template"], "no_such_template"),
    (["--template", "tshirt", "--guidance", "ism"], "--model"),
    (["--template", "tshirt", "--spec", "{not json"], "not valid JSON"),
    (["--template", "tshirt", "--spec", '{"fit": {"length": "ankle-ish"}}'], "ankle-ish"),
    (["--template", "tshirt", "--spec", '{"colour": "red"}'], "colour"),
])
def test_bad_input_exits_2_with_one_line(avatar, capsys, extra, message):
    assert main(["fit", "--avatar", str(avatar), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_missing_avatar_exits_2(tmp_path, capsys):
    assert main(["fit", "--avatar", str(tmp_path / "nope.usda"), "--template", "tshirt"]) == 2
    assert "nope.usda" in capsys.readouterr().err
