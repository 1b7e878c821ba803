"""The fit's verdict: targets measured per vertex and per cuff by code that is not the loss, and a
fit that fails says so (exit 3, one line per failed check).

Each garment here is built with a known defect whose size is set by construction (a hem tilted by
3 cm either way, cuffs 4 cm either side of the elbow, a neckline 3 cm deep at the centre front),
so the expected figures are the construction's, not the measuring code's.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from tailor_warp.fit.measure import GarmentMeasures
from tailor_warp.fit.report import FitReport
from tailor_warp.fit.targets import Target
from tailor_warp.fit.verdict import LIMITS, Check, fit_checks, neckline_measure, sleeve_measure, target_measure
from tailor_warp.kernels import body_mesh
from tailor_warp.types import Garment

SEGMENTS = 48


@pytest.fixture(scope="module")
def body():
    from tailor_warp.body import build_body

    return build_body()


def rings_garment(rings: list[np.ndarray], labels: dict[str, list[int]], category: str) -> Garment:
    """A garment whose vertices are the given rings (each SEGMENTS points) joined ring to ring by
    quads split in two; ``labels`` names rings as boundary loops."""
    v = np.concatenate(rings)
    faces = []
    for r in range(len(rings) - 1):
        for j in range(SEGMENTS):
            a, b = r * SEGMENTS + j, r * SEGMENTS + (j + 1) % SEGMENTS
            faces += [[a, b, a + SEGMENTS], [b, b + SEGMENTS, a + SEGMENTS]]
    f = np.array(faces, dtype=np.int32)
    boundaries = {label: [np.arange(i * SEGMENTS, (i + 1) * SEGMENTS) for i in idx] for label, idx in labels.items()}
    return Garment(name="g", template="g", category=category, vertices=v, faces=f, uv=np.zeros((len(v), 2), np.float32),
                   uv_faces=f.copy(), panels=["g"], panel_of_face=np.zeros(len(f), np.int32), boundaries=boundaries,
                   mirror=np.full(len(v), -1, np.int32), skin_joints=np.zeros((len(v), 1), np.int32),
                   skin_weights=np.ones((len(v), 1), np.float32))


def tilted_skirt(body, hem_target: float, tilt: float) -> Garment:
    """A tube skirt whose hem is ``tilt`` higher at the front and lower at the back than
    ``hem_target``, level on average (the vertices are evenly spaced round the hem)."""
    m = body.measurements
    r = 1.3 * m["hip_circumference"] / (2 * np.pi)
    theta = 2 * np.pi * np.arange(SEGMENTS) / SEGMENTS  # 0 at the front (+z)
    waist = np.stack([r * np.sin(theta), np.full(SEGMENTS, m["waist_height"]), r * np.cos(theta)], 1)
    hem = np.stack([r * np.sin(theta), hem_target + tilt * np.cos(theta), r * np.cos(theta)], 1)
    rows = [waist + f * (hem - waist) for f in np.linspace(0.0, 1.0, 16)]  # square-ish quads
    return rings_garment(rows, {"waist": [0], "hem": [len(rows) - 1]}, "lower")


def cuff_ring(body, side: str, arc: float, radius: float = 0.05) -> np.ndarray:
    """A ring round the ``side`` arm, centred on the bone ``arc`` meters from the shoulder landmark."""
    lm = body.landmarks
    points = [np.asarray(lm[f"{k}_{side}"], dtype=np.float64) for k in ("shoulder", "elbow", "wrist")]
    upper = np.linalg.norm(points[1] - points[0])
    a, b = (points[0], points[1]) if arc <= upper else (points[1], points[2])
    along = arc if arc <= upper else arc - upper
    axis = (b - a) / np.linalg.norm(b - a)
    center = a + along * axis
    e1 = np.cross(axis, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    theta = 2 * np.pi * np.arange(SEGMENTS) / SEGMENTS
    return center + radius * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)


def test_a_tilted_hem_level_on_average_fails(body):
    floor = float(body.vertices[:, 1].min())
    target = body.measurements["knee_height"] + 0.05
    skirt = tilted_skirt(body, floor + target, tilt=0.03)
    # the loss's measure sees the mean only: it reports the tilted hem as on target
    loss_view = GarmentMeasures(skirt, body, body_mesh(body.vertices, body.faces)).measure(torch.as_tensor(skirt.vertices))
    assert loss_view["hem_height"].item() == pytest.approx(target, abs=1e-9)
    measure = target_measure("hem_height", skirt.vertices, skirt, body, target)
    assert measure.error_cm == pytest.approx(3.0, abs=1e-6)  # the front and back vertices, by construction
    assert measure.spread_cm == pytest.approx(6.0, abs=1e-6)
    checks = fit_checks(skirt, np.zeros(1000), {"hem_height": (Target("hem_height", target, "length=knee"), measure)}, 0, False)
    (failed,) = [c for c in checks if not c.passed]
    assert failed.name == "hem_height" and failed.value == pytest.approx(3.0, abs=1e-6)
    assert failed.line().startswith("hem_height 3.00 cm (limit <= 1.5 cm): length=knee")
    level = target_measure("hem_height", tilted_skirt(body, floor + target, tilt=0.0).vertices, skirt, body, target)
    assert level.error_cm == pytest.approx(0.0, abs=1e-9) and level.spread_cm == pytest.approx(0.0, abs=1e-9)


def test_one_long_and_one_short_sleeve_fail_though_their_mean_is_on_target(body):
    lm = body.landmarks
    elbow = float(np.mean([np.linalg.norm(lm[f"elbow_{s}"] - lm[f"shoulder_{s}"]) for s in ("left", "right")]))
    sleeves = rings_garment([cuff_ring(body, "left", elbow + 0.04), cuff_ring(body, "right", elbow - 0.04)],
                            {"cuff_left": [0], "cuff_right": [1]}, "upper")
    sleeves.faces = np.zeros((0, 3), np.int32)  # two separate cuffs: no surface between the arms
    measure = sleeve_measure(sleeves.vertices, sleeves, body, elbow)
    assert measure.parts["cuff_left"] == pytest.approx(4.0, abs=1e-6)
    assert measure.parts["cuff_right"] == pytest.approx(-4.0, abs=1e-6)
    assert measure.error_cm == pytest.approx(4.0, abs=1e-6)
    assert measure.spread_cm == pytest.approx(8.0, abs=1e-6)
    assert measure.error_cm > LIMITS["target_cm"]


def test_neckline_depth_is_read_where_the_opening_crosses_the_centre_front(body):
    base = np.asarray(body.landmarks["neck_base"], dtype=np.float64)
    # a neck loop 2 cm above the base at the back dipping to 3 cm below it at the front, with no
    # vertex on x = 0 at the front: the crossing is between the two vertices either side of it
    theta = 2 * np.pi * (np.arange(SEGMENTS) + 0.5) / SEGMENTS
    y = base[1] + 0.02 - 0.05 * (1 + np.cos(theta)) / 2
    loop = np.stack([0.07 * np.sin(theta), y, base[2] + 0.06 * np.cos(theta)], 1)
    collar = rings_garment([loop, loop + [0.0, 0.05, 0.0]], {"neck": [0]}, "upper")
    measure = neckline_measure(collar.vertices, collar, body, 0.10)
    expected = 0.05 * (1 + np.cos(np.pi / SEGMENTS)) / 2 - 0.02  # both neighbours sit at theta = +-pi/SEGMENTS
    assert measure.after == pytest.approx(expected, abs=1e-9)
    assert measure.error_cm == pytest.approx(abs(expected - 0.10) * 100, abs=1e-7)


def test_report_fails_with_one_line_per_failed_check():
    checks = [Check("penetration", 3.2, 0.1, "%", False, "deepest 9.0 mm"), Check("min_angle", 20.0, 15.0, "deg", True, at_least=True),
              Check("sleeve_end", 4.0, 1.5, "cm", False, "cuff_left +4.0 cm")]
    report = FitReport("t", "measure", 3, 1, 1, 0.0, 1, 0.0, 0.0, 0.0, 0.0, 0.0, None, 20.0, 20.0, 0, 0, 0, checks=checks)
    assert not report.passed
    assert report.failures() == ["penetration 3.20 % (limit <= 0.1 %): deepest 9.0 mm",
                                 "sleeve_end 4.00 cm (limit <= 1.5 cm): cuff_left +4.0 cm"]
    assert report.to_dict()["failures"] == report.failures() and report.to_dict()["passed"] is False
    assert not FitReport("t", "measure", 3, 1, 1, 0.0, 1, 0.0, 0.0, 0.0, 0.0, 0.0, None, 20.0, 20.0, 0, 0, 0).passed


def test_tailor_fit_exits_3_naming_every_missed_target(body, tmp_path, capsys):
    from tailor_warp.body import write_avatar
    from tailor_warp.cli import main

    avatar = write_avatar(tmp_path / "avatar", body)
    # a t-shirt asked for a hem 40 cm lower and sleeves 25 cm longer, given two iterations to get there
    # (deltas: the pattern is cut to length and sleeve words, so words would be met before the fit)
    spec = json.dumps({"fit": {"length_delta_cm": 40, "sleeve_delta_cm": 25}})
    code = main(["fit", "--avatar", str(avatar), "--template", "tshirt", "--iters", "2", "--samples", "1000", "--spec", spec])
    assert code == 3
    lines = capsys.readouterr().err.strip().splitlines()
    failed = [line for line in lines if "failed:" in line]
    assert any("hem_height" in line and "length_delta_cm=40" in line for line in failed)
    assert any("sleeve_end" in line and "sleeve_delta_cm=25" in line for line in failed)
    report = json.loads((avatar.parent / "report.json").read_text())["fit"]["tshirt"]
    assert report["passed"] is False
    assert len(report["failures"]) == len(failed)


@pytest.mark.slow  # a whole generate with its drape: about 40 s of CPU
def test_generate_records_a_failed_fit_as_not_ready(tmp_path):
    from tailor_warp.pipeline import GenerateSettings, generate
    from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec

    # a pencil skirt asked to be 30 cm longer than cut, in two iterations: the fit cannot get there
    spec = AvatarSpec(prompt="", body=BodySpec(), garments=[GarmentSpec("lower", "skirt_pencil", fit={"length_delta_cm": 30.0})])
    settings = GenerateSettings(cache_dir=str(tmp_path / "cache"), fit_iterations=2, fit_samples=500, sim_frames=60,
                                previews=False, progress=False)
    summary = generate(spec, tmp_path / "out", settings=settings)
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert summary["ready"] is False and report["ready"] is False  # whatever simcheck says of the drape
    assert any(line.startswith("skirt_pencil: hem_height") and "length_delta_cm=30.0" in line for line in report["fit_failures"])
    assert report["fit"]["skirt_pencil"]["passed"] is False
