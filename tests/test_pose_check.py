"""The posed-penetration check (tailor_warp.sim.pose) and `tailor simcheck --pose`.

UsdSkel's skinning is compared with our own numpy LBS (two implementations); the self-contact rule
against two overlapping spheres, where inside and overlap are known analytically; the checker
must fail a t-shirt whose weights are forced onto one joint, for that reason alone.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import trimesh

from tailor_warp.body import build_body, pose_body
from tailor_warp.posing import POSES, named_pose
from tailor_warp.sim.pose import (
    INSIDE_FRACTION_LIMIT,
    SELF_PROBE_M,
    garment_in_pose,
    posed_penetration,
    self_intersecting,
    usdskel_skinned_points,
)

RADIUS = 0.1


@pytest.fixture(scope="module")
def body():
    return build_body()


@pytest.fixture(scope="module")
def tshirt(body):
    from tailor_warp.garments import build_garment

    return build_garment("tshirt", body, edge_length=0.02, device="cpu")


@pytest.mark.parametrize("pose", list(POSES))
def test_usdskel_skinning_agrees_with_our_lbs(body, pose):
    rotations = named_pose(body.skeleton, pose)
    ours = pose_body(body, rotations)
    usd = usdskel_skinned_points(body.skeleton, rotations, body.vertices, body.skin_joints, body.skin_weights)
    assert np.abs(usd - ours).max() < 1e-5  # float32 points in UsdSkel
    assert np.abs(ours - body.vertices).max() > 0.1  # and the pose moved something


def _spheres(gap: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two closed spheres of RADIUS as one mesh, centres ``gap`` apart on x: (vertices, faces, centre of each vertex)."""
    a = trimesh.creation.icosphere(subdivisions=4, radius=RADIUS)
    b = a.copy()
    b.apply_translation([gap, 0.0, 0.0])
    vertices = np.concatenate([a.vertices, b.vertices])
    faces = np.concatenate([a.faces, b.faces + len(a.vertices)])
    centres = np.concatenate([np.zeros((len(a.vertices), 3)), np.tile([gap, 0.0, 0.0], (len(b.vertices), 1))])
    return vertices, faces, centres


def test_self_intersecting_skin_is_the_skin_inside_the_other_part():
    vertices, faces, centres = _spheres(0.15)
    other = np.where(centres[:, :1] == 0.0, [[0.15, 0.0, 0.0]], [[0.0, 0.0, 0.0]])
    normals = (vertices - centres) / RADIUS
    probe = np.linalg.norm(vertices + SELF_PROBE_M * normals - other, axis=1)  # analytic: the probe inside the other sphere
    flagged = self_intersecting(vertices, faces)
    clear = np.abs(probe - RADIUS) > 0.002  # away from the tessellated intersection curve
    np.testing.assert_array_equal(flagged[clear], (probe < RADIUS)[clear])
    assert flagged.sum() > 100
    assert not self_intersecting(*_spheres(0.25)[:2]).any()  # apart: no vertex flagged


def test_penetration_counts_the_inside_and_drops_the_self_contact():
    vertices, faces, _ = _spheres(0.15)
    points = np.array([
        [-0.05, 0.0, 0.0],   # 5 cm inside the first sphere, far from the overlap: counted
        [0.075, 0.0, 0.0],   # in the lens both spheres share: its closest skin is skin inside skin
        [-0.15, 0.0, 0.0],   # outside
    ])
    result = posed_penetration(vertices, faces, points)
    assert result.inside == pytest.approx(1 / 3) and result.excluded == pytest.approx(1 / 3)
    assert result.deepest == pytest.approx(0.05, abs=0.001)
    apart = posed_penetration(*_spheres(0.25)[:2], points)  # the same point, no overlap: counted
    assert apart.inside == pytest.approx(2 / 3) and apart.excluded == 0.0


def test_checker_fails_weights_forced_onto_one_joint(body, tshirt):
    """Arms raised forward through sleeves pinned to the chest: caught; the garment's own weights pass."""
    chest = body.skeleton.joint_names.index("spine03")
    pinned = replace(tshirt, skin_joints=np.full_like(tshirt.skin_joints, chest),
                     skin_weights=np.tile(np.array([1.0, 0, 0, 0], dtype=np.float32), (len(tshirt.vertices), 1)))
    rotations = named_pose(body.skeleton, "arms-forward")
    forced, own = garment_in_pose(body, pinned, rotations), garment_in_pose(body, tshirt, rotations)
    assert not forced.passed and forced.inside > 4 * INSIDE_FRACTION_LIMIT and forced.deepest > 0.01  # 2.9 % measured
    assert own.passed


@pytest.fixture(scope="module")
def avatar(body, tshirt, tmp_path_factory):
    from tailor_warp.body import write_avatar
    from tailor_warp.usd.garment import write_garment_layer

    path = write_avatar(tmp_path_factory.mktemp("posed"), body)
    write_garment_layer(path, tshirt)
    return path


def test_cli_pose_bad_input(avatar, capsys):
    from tailor_warp.cli import main

    assert main(["simcheck", str(avatar), "--pose", "jump", "--no-write"]) == 2
    assert "unknown pose 'jump'" in capsys.readouterr().err
    assert main(["simcheck", str(avatar), "--pose", "walk", "--arms-down", "--no-write"]) == 2
    assert "choose one body motion" in capsys.readouterr().err


@pytest.mark.slow  # a 55-frame drape with the body moving: about a minute on the shared CPU
@pytest.mark.parametrize("pose", ["arms-down", "walk"])
def test_cli_pose_drapes_into_the_pose_and_reports_it(avatar, body, pose, capsys):
    from tailor_warp.cli import main
    from tailor_warp.sim.pose import POSE_FRAMES

    code = main(["simcheck", str(avatar), "--pose", pose, "--frames", "55", "--all-frames", "--no-write", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert report["settings"]["pose"] == pose and report["frames"] == 55 > POSE_FRAMES
    (garment,) = report["garments"]
    checks = {c["name"]: c for c in garment["checks"]}
    assert checks["posed_skin_inside"]["stage"] == "pose"
    assert code == (0 if report["verdict"] == "READY" else 3)
    assert code == 3 or all(c["passed"] for c in garment["checks"])
