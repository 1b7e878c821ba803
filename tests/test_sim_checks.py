"""Every drape check fails for its own reason, with the value it must have, and no other does.

No simulation runs here: each test hands ``drape_checks`` (or ``mesh_checks``) frames built by
hand around a capsule "body" whose signed distance is analytic (distance to its axis segment
minus its radius), so every expected value is worked out from the geometry, not from the code.
The baseline is a hood 1 cm outside the capsule's top, resting still on its own shape as pattern;
each test breaks one thing.
"""

from __future__ import annotations

import igl
import numpy as np
import pytest

from tailor_warp.bench.sim import capsule_surface
from tailor_warp.errors import InvalidParameterError
from tailor_warp.sim import DEFAULT_THRESHOLDS, DrapeSettings
from tailor_warp.sim.drape import grain_frames
from tailor_warp.sim.mesh_checks import mesh_checks
from tailor_warp.sim.metrics import DrapeTiming, drape_checks

RADIUS, Y0, Y1 = 0.15, 0.3, 1.45
BODY_V, BODY_F = capsule_surface(RADIUS, Y0, Y1, 0.03)
FRAMES, RAMP = 60, 15
SETTLED = FRAMES - 10


def capsule_sdf(points: np.ndarray) -> np.ndarray:
    """Exact signed distance to the capsule (negative inside)."""
    p = np.asarray(points, dtype=np.float64)
    y = np.clip(p[:, 1], Y0 + RADIUS, Y1 - RADIUS)
    return np.linalg.norm(p - np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=1), axis=1) - RADIUS


def hood():
    return capsule_surface(RADIUS + 0.01, Y0, Y1 + 0.01, 0.03, bottom=0.9)


def checks_of(frames: np.ndarray, faces: np.ndarray, rest=None, energy=None, timing: DrapeTiming | None = None) -> dict:
    n = len(frames) - 1
    timing = timing or DrapeTiming(SETTLED, RAMP)
    checks, _, _ = drape_checks(
        frames, faces, grain_frames(frames[0], faces) if rest is None else rest, np.zeros(n),
        np.zeros(n) if energy is None else energy, np.full(frames.shape[1], 0.01), BODY_V, BODY_F, capsule_sdf,
        DEFAULT_THRESHOLDS, timing,
    )
    return {c.name: c for c in checks}


def still(vertices: np.ndarray, frames: int = FRAMES) -> np.ndarray:
    return np.repeat(np.asarray(vertices, dtype=np.float32)[None], frames + 1, axis=0)


def failed(checks: dict) -> set[str]:
    return {name for name, c in checks.items() if not c.passed}


def test_a_garment_at_rest_on_its_pattern_passes_every_check():
    v, f = hood()
    checks = checks_of(still(v), f)
    assert failed(checks) == set()
    assert checks["full_gravity_frames"].value == FRAMES - RAMP and checks["settled"].value == 1


def test_too_few_frames_at_full_gravity():
    v, f = hood()
    checks = checks_of(still(v, RAMP + 20), f, timing=DrapeTiming(RAMP + 15, RAMP))
    assert failed(checks) == {"full_gravity_frames"} and checks["full_gravity_frames"].value == 20


def test_never_settled():
    v, f = hood()
    checks = checks_of(still(v), f, timing=DrapeTiming(None, RAMP))
    assert failed(checks) == {"settled"} and checks["settled"].value == 0


def test_a_garment_still_sliding_after_the_stop_rule_fails_static_equilibrium():
    v, f = hood()
    frames = still(v)
    for t in range(SETTLED + 1, FRAMES + 1):  # 1 mm a frame (away from the body) after the stop rule's frames
        frames[t] = frames[t - 1] + np.array([0.0, 0.001, 0.0], dtype=np.float32)
    checks = checks_of(frames, f)
    assert failed(checks) == {"static_equilibrium"} and checks["static_equilibrium"].value == 100.0
    # the same motion in the frames before settling is not in the window the check measures
    early = still(v)
    for t in range(1, SETTLED + 1):
        early[t] = early[t - 1] + np.array([0.0, 0.001, 0.0], dtype=np.float32)
    early[SETTLED:] = early[SETTLED]
    assert checks_of(early, f)["static_equilibrium"].value == 0.0


def test_kinetic_energy_in_the_verification_window():
    v, f = hood()
    energy = np.zeros(FRAMES)
    mass = 0.01 * len(v)
    energy[SETTLED + 3] = 0.5 * mass * 0.1**2  # the whole garment at 10 cm/s for one frame
    checks = checks_of(still(v), f, energy=energy)
    assert failed(checks) == {"kinetic_energy"}
    assert checks["kinetic_energy"].value == pytest.approx(0.5 * 0.1**2)


def test_pattern_fifteen_percent_too_small_fails_peak_and_p95_strain():
    v, f = hood()
    checks = checks_of(still(v), f, rest=0.85 * grain_frames(v, f))
    assert failed(checks) == {"peak_strain", "strain_p95"}
    assert checks["strain_p95"].value == pytest.approx(1 / 0.85 - 1, rel=1e-4)  # float32 frames
    assert checks["peak_strain"].value == pytest.approx(1 / 0.85 - 1, rel=1e-4)
    # on a pattern the report splits that strain: the weft and the grain stretched alike, no shear
    rest = 0.85 * grain_frames(v, f)
    _, metrics, _ = drape_checks(still(v), f, rest, np.zeros(FRAMES), np.zeros(FRAMES), np.full(len(v), 0.01), BODY_V, BODY_F,
                                 capsule_sdf, DEFAULT_THRESHOLDS, DrapeTiming(SETTLED, RAMP), pattern_axes=True)
    assert metrics["weft_stretch_p95"] == pytest.approx(1 / 0.85 - 1, rel=1e-4)
    assert metrics["grain_stretch_p95"] == pytest.approx(1 / 0.85 - 1, rel=1e-4)
    assert metrics["shear_p95_deg"] == pytest.approx(0.0, abs=0.01)
    assert metrics["compression_p95"] == pytest.approx(0.0, abs=1e-4)  # stretched both ways: nothing compressed


def test_pattern_ten_percent_too_large_is_compression_not_strain():
    """A garment smaller than its pattern is compressed (it would buckle or push off the body):
    no stretch for the strain checks, and the report's compression is 1 - 1 / 1.1."""
    v, f = hood()
    checks = checks_of(still(v), f, rest=1.1 * grain_frames(v, f))
    assert "strain_p95" not in failed(checks) and checks["strain_p95"].value == pytest.approx(1 / 1.1 - 1, rel=1e-4)
    _, metrics, _ = drape_checks(still(v), f, 1.1 * grain_frames(v, f), np.zeros(FRAMES), np.zeros(FRAMES), np.full(len(v), 0.01),
                                 BODY_V, BODY_F, capsule_sdf, DEFAULT_THRESHOLDS, DrapeTiming(SETTLED, RAMP))
    assert metrics["compression_p95"] == pytest.approx(1 - 1 / 1.1, rel=1e-4)


def test_drift_mean_and_max():
    v, f = hood()
    frames = still(v)
    frames[1:] -= np.array([0.0, 0.05, 0.0], dtype=np.float32)  # the hood dropped 5 cm (onto nothing)
    checks = checks_of(frames, f)
    assert {"drift_mean"} <= failed(checks) <= {"drift_mean", "penetration_depth", "surface_inside", "body_crossings"}
    assert checks["drift_mean"].value == pytest.approx(0.05, abs=1e-6)


def test_extent_growth():
    v, f = hood()
    frames = still(v)
    centre = v.mean(axis=0)
    frames[1:] = (centre + 2.0 * (v - centre)).astype(np.float32)
    checks = checks_of(frames, f, rest=2.0 * grain_frames(v, f))  # grown with its pattern: no strain
    assert "extent_growth" in failed(checks) and checks["extent_growth"].value == pytest.approx(2.0, rel=1e-5)
    assert checks["peak_strain"].passed


def test_non_finite_positions():
    v, f = hood()
    frames = still(v)
    frames[-1, 7] = np.nan
    checks = checks_of(frames, f)
    assert checks["non_finite"].value == 1 and not checks["non_finite"].passed
    assert not checks["max_speed"].passed


def test_vertex_penetration_depth():
    v, f = hood()
    frames = still(v)
    frames[1:] -= np.array([0.0, 0.0, 0.03], dtype=np.float32)  # back wall 2 cm inside the body
    checks = checks_of(frames, f)
    expected = float(-capsule_sdf(v - [0.0, 0.0, 0.03]).min())
    assert "penetration_depth" in failed(checks) and checks["penetration_depth"].value == pytest.approx(expected, abs=1e-6)
    assert expected > 0.015


def test_a_sheet_through_the_body_with_every_vertex_outside():
    # two triangles at y = 1 spanning 60 x 60 cm: corners 42 cm from the axis, the middle inside
    s = 0.3
    v = np.array([[-s, 1.0, -s], [s, 1.0, -s], [s, 1.0, s], [-s, 1.0, s]])
    f = np.array([[0, 2, 1], [0, 3, 2]])
    checks = checks_of(still(v), f, timing=DrapeTiming(SETTLED, RAMP))
    assert checks["penetration_depth"].value == 0.0  # what a vertex-only test sees
    # cloth edges through the body: only the diagonal passes through; body edges through the
    # sheet: every body edge with ends on both sides of y = 1 (all lie within the sheet)
    e = igl.edges(BODY_F)
    through_sheet = int(np.count_nonzero((BODY_V[e[:, 0], 1] - 1.0) * (BODY_V[e[:, 1], 1] - 1.0) < 0))
    assert checks["body_crossings"].value == 1 + through_sheet and not checks["body_crossings"].passed
    # samples more than 2 mm inside: the share of the sheet within r - 2 mm of the axis
    share = 100.0 * np.pi * (RADIUS - 0.002) ** 2 / (2 * s) ** 2
    assert checks["surface_inside"].value == pytest.approx(share, abs=1.0) and not checks["surface_inside"].passed


def test_self_intersections_of_two_crossing_sheets():
    a = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]  # in z = 0, diagonal along y = x
    b = [[-0.3, 0, -1], [0.7, 0, -1], [0.7, 0, 1], [-0.3, 0, 1]]  # in y = 0
    v = np.array(a + b, dtype=np.float64) * 0.1 + [0.0, 2.0, 0.0]  # above the body
    f = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    checks = checks_of(still(v), f)
    # b's sides x = -0.3 and 0.7 and its diagonal cross a at (-0.3, 0), (0.7, 0), (0.2, 0);
    # a's diagonal crosses b at (0, 0): 4 edge-triangle crossings
    assert checks["self_intersections"].value == 4
    tight = DEFAULT_THRESHOLDS.__class__(self_intersections=3)
    n = FRAMES
    result, _, _ = drape_checks(still(v), f, grain_frames(v, f), np.zeros(n), np.zeros(n), np.full(len(v), 0.01), BODY_V, BODY_F,
                                capsule_sdf, tight, DrapeTiming(SETTLED, RAMP))
    assert [c.name for c in result if not c.passed] == ["self_intersections"]


def test_sliver_triangles_fail_the_mesh_check():
    v = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.05, 0.002, 0.0], [0.05, 0.1, 0.0]])
    f = np.array([[0, 1, 2], [0, 2, 3]])
    checks = {c.name: c for c in mesh_checks(v, f, DEFAULT_THRESHOLDS)[0]}
    # triangle 0: longest edge 0.1, altitude 0.002: aspect 50 > 20; triangle 1 is well shaped
    assert checks["sliver_triangles"].value == 1 and not checks["sliver_triangles"].passed


def test_frame_counts_that_cannot_settle_are_bad_input():
    with pytest.raises(InvalidParameterError, match="frames >= 55"):
        DrapeSettings(frames=54)
    assert DrapeSettings(frames=55).min_frames == 55
