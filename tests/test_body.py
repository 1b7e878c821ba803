"""Body stage: conventions, human inputs, measurements, landmarks, posing.

The Anny model is built once per process (``tailor_warp.body.model.anny_model`` is cached), so
every test here after the first costs a fraction of a second per body.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from tailor_warp.body import arms_down_pose, build_body, pose_body, pose_skeleton, skin_points
from tailor_warp.body.human import anny_age
from tailor_warp.body.measurements import MeshEdges, section_loops
from tailor_warp.errors import InvalidParameterError
from tailor_warp.spec import BodySpec

REQUIRED_LANDMARKS = [
    "neck_base", "crown", "waist", "bust", "hips", "crotch", "nose",
    *(f"{stem}_{side}" for stem in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "heel", "toe")
      for side in ("left", "right")),
]


@pytest.fixture(scope="module")
def adult():
    return build_body()


def test_average_adult_is_in_our_frame(adult):
    v = adult.vertices
    assert abs(v[:, 1].min()) < 1e-3  # soles on y = 0
    extent = v.max(axis=0) - v.min(axis=0)
    assert extent[1] > 1.4 * extent[0] and extent[1] > 3 * extent[2]  # height along Y (A-pose arms widen X)
    marks = adult.landmarks
    for side in ("left", "right"):
        assert marks[f"toe_{side}"][2] > marks[f"heel_{side}"][2] + 0.15  # facing +Z
    assert marks["nose"][2] > marks["crown"][2]
    # The body's left is +X: with Y up and facing +Z, up x forward points to the body's left.
    left = np.cross([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    assert np.dot(marks["wrist_left"] - marks["wrist_right"], left) > 0.5
    # Symmetry plane x = 0: the mesh mirrored across X lands on itself.
    mirrored = v * [-1.0, 1.0, 1.0]
    from scipy.spatial import cKDTree

    assert cKDTree(v).query(mirrored)[0].max() < 2e-3


def test_mesh_is_triangles_with_outward_normals_and_valid_uvs(adult):
    v, f = adult.vertices, adult.faces
    assert f.shape[1] == 3 and f.min() >= 0 and f.max() < len(v)
    assert adult.uv_faces.shape == f.shape and adult.uv_faces.max() < len(adult.uv)
    assert np.all((adult.uv >= -1e-6) & (adult.uv <= 1 + 1e-6))
    # Divergence theorem: a closed-ish outward-wound surface has positive signed volume.
    corners = v[f]
    signed_volume = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0
    assert signed_volume > 0.03  # an adult is ~0.06-0.09 m^3


def test_skin_weights_are_normalised_top_k(adult):
    w, j = adult.skin_weights, adult.skin_joints
    assert w.shape == j.shape and w.shape[0] == len(adult.vertices)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-5)
    assert np.all(w >= 0) and np.all(np.diff(w, axis=1) <= 1e-7)  # strongest first
    assert j.min() >= 0 and j.max() < len(adult.skeleton.joint_names)


def test_skeleton_is_ordered_and_rigid(adult):
    sk = adult.skeleton
    assert sk.parents[0] == -1 and np.all(sk.parents[1:] < np.arange(1, len(sk.parents)))
    rotations = sk.rest_world[:, :3, :3]
    np.testing.assert_allclose(rotations @ rotations.transpose(0, 2, 1), np.tile(np.eye(3), (len(rotations), 1, 1)), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-9)
    assert all(name.replace("_", "").isalnum() for name in sk.joint_names)  # valid USD identifiers


def test_landmarks_are_present_and_in_anatomical_order(adult):
    marks = adult.landmarks
    assert set(REQUIRED_LANDMARKS) <= set(marks)
    for side, sign in (("left", 1), ("right", -1)):
        for stem in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
            assert sign * marks[f"{stem}_{side}"][0] > 0.02
    y = {name: marks[name][1] for name in marks}
    order = ["ankle_left", "knee_left", "crotch", "hips", "waist", "bust", "shoulder_left", "neck_base", "nose", "crown"]
    assert all(y[a] < y[b] for a, b in itertools.pairwise(order)), {n: round(y[n], 3) for n in order}
    assert np.isclose(marks["crown"][1], adult.vertices[:, 1].max())


def test_scalp_is_the_top_and_back_of_the_head(adult):
    scalp = adult.vertices[adult.scalp]
    assert len(adult.scalp) > 300
    assert np.argmax(adult.vertices[:, 1]) in set(adult.scalp.tolist())  # the crown grows hair
    assert scalp[:, 1].min() > adult.landmarks["neck_base"][1]
    assert np.linalg.norm(scalp - adult.landmarks["nose"], axis=1).min() > 0.05  # not the face


def _independent_girth(vertices, faces, y, midline_z):
    """Girth from trimesh's own plane section, hull perimeter by sorting hull vertices by angle."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    section = mesh.section(plane_origin=[0, y, 0], plane_normal=[0, 1, 0])
    best = None
    for entity_points in section.discrete:
        xz = entity_points[:, [0, 2]]
        if len(xz) < 8:
            continue
        hull = xz[ConvexHull(xz).vertices]
        centre = hull.mean(axis=0)
        ring = hull[np.argsort(np.arctan2(hull[:, 1] - centre[1], hull[:, 0] - centre[0]))]
        edge, to_midline = np.roll(ring, -1, axis=0) - ring, np.array([0.0, midline_z]) - ring
        inside = np.all(edge[:, 0] * to_midline[:, 1] - edge[:, 1] * to_midline[:, 0] >= 0)
        if inside:
            best = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1).sum()
    return best


def test_circumferences_match_an_independent_section(adult):
    midline_z = adult.landmarks["hips_joint"][2]
    for name, level in (("waist_circumference", "waist_height"), ("hip_circumference", "hip_height")):
        expected = _independent_girth(adult.vertices, adult.faces, adult.measurements[level], midline_z)
        assert expected is not None
        assert adult.measurements[name] == pytest.approx(expected, abs=1e-6)


def test_section_loops_are_closed_curves_on_the_plane(adult):
    loops = section_loops(adult.vertices, MeshEdges.of(adult.faces), adult.measurements["waist_height"])
    assert len(loops) >= 3  # torso and two forearms/hands at waist height in the A-pose
    for loop in loops:
        np.testing.assert_allclose(loop.points[:, 1], adult.measurements["waist_height"], atol=1e-12)


def test_measurements_are_plausible_for_an_adult(adult):
    m = adult.measurements
    assert 1.5 < m["height"] < 1.9
    assert 0.5 < m["waist_circumference"] < m["hip_circumference"] < 1.3
    assert 0.6 < m["bust_circumference"] < 1.3
    assert 0.35 * m["height"] < m["inseam"] < 0.55 * m["height"]
    assert 0.28 * m["height"] < m["arm_length"] < 0.38 * m["height"]
    assert 0.2 < m["shoulder_width"] < 0.5


def test_height_phenotype_sweep_gives_strictly_taller_bodies():
    heights = [build_body(BodySpec(phenotypes={"height": h})).measurements["height"] for h in np.linspace(0, 1, 5)]
    assert all(b > a + 0.01 for a, b in itertools.pairwise(heights)), heights


def test_weight_sweep_gives_strictly_larger_waist():
    waists = [
        build_body(BodySpec(phenotypes={"weight": w, "gender": 0.3})).measurements["waist_circumference"]
        for w in np.linspace(0, 1, 5)
    ]
    assert all(b > a for a, b in itertools.pairwise(waists)), waists


@pytest.mark.parametrize(
    ("height_cm", "phenotypes", "age"),
    [(150.0, {"gender": 1.0}, None), (165.0, {"gender": 0.5, "weight": 0.8}, 40.0), (172.0, {"gender": 0.2}, 35.0),
     (188.0, {"gender": 0.0, "weight": 0.2}, 25.0), (120.0, {}, 7.0)],
)
def test_requested_height_lands_within_2cm(height_cm, phenotypes, age):
    body = build_body(BodySpec(phenotypes=phenotypes, height_cm=height_cm, age_years=age))
    real = body.vertices[:, 1].max() - body.vertices[:, 1].min()
    assert abs(real * 100 - height_cm) < 2.0


def test_unreachable_height_names_the_achievable_range():
    with pytest.raises(InvalidParameterError, match=r"expected a height in \[\d+\.\d, \d+\.\d\] cm"):
        build_body(BodySpec(age_years=6, height_cm=180))


# WHO height-for-age medians (cm): Child Growth Standards (2006) for 2 and 5 years, Growth
# Reference 5-19 years (2007) for 10, 15 and 18 years. An independent reference for the age mapping.
WHO_MEDIAN_CM = {
    0.0: {2: 87.1, 5: 110.0, 10: 137.8, 15: 169.0, 18: 176.1},
    1.0: {2: 85.7, 5: 109.4, 10: 138.6, 15: 161.7, 18: 163.1},
}


@pytest.mark.parametrize("gender", [0.0, 1.0])
def test_age_in_years_gives_who_median_heights(gender):
    for years, median in WHO_MEDIAN_CM[gender].items():
        body = build_body(BodySpec(phenotypes={"gender": gender}, age_years=years))
        assert abs(body.measurements["height"] * 100 - median) < 5.0, (years, body.measurements["height"])


def test_age_mapping_respects_anny_anchors():
    # Anny: child at 1/3, young adult at 2/3, old at 1.
    assert anny_age(6) < 1 / 3 < anny_age(11)
    assert anny_age(14) < 2 / 3 < anny_age(18)
    assert anny_age(25) < anny_age(50) < anny_age(90) < 1.0
    assert build_body(BodySpec(age_years=1.0)).phenotypes["age"] == pytest.approx(anny_age(1.0))


def test_unknown_local_change_lists_nearest_names():
    with pytest.raises(InvalidParameterError, match="buttocks-volume-incr"):
        build_body(BodySpec(local_changes={"buttocks-volume-inc": 0.5}))


def test_local_change_moves_the_mesh(adult):
    bigger = build_body(BodySpec(local_changes={"buttocks-volume-incr": 1.0}))
    assert bigger.measurements["hip_circumference"] > adult.measurements["hip_circumference"] + 0.005


def test_rest_pose_skinning_is_identity(adult):
    world = pose_skeleton(adult.skeleton, None)
    np.testing.assert_allclose(world, adult.skeleton.rest_world, atol=1e-12)
    np.testing.assert_allclose(pose_body(adult, None), adult.vertices, atol=1e-12)


def test_posing_keeps_bone_lengths_and_matches_a_hand_rigid_rotation(adult):
    sk = adult.skeleton
    rng = np.random.default_rng(0)
    rotations = Rotation.random(len(sk.joint_names), random_state=rng).as_matrix()
    world = pose_skeleton(sk, rotations)
    has_parent = sk.parents >= 0
    rest_len = np.linalg.norm(sk.rest_world[has_parent, :3, 3] - sk.rest_world[sk.parents[has_parent], :3, 3], axis=1)
    posed_len = np.linalg.norm(world[has_parent, :3, 3] - world[sk.parents[has_parent], :3, 3], axis=1)
    np.testing.assert_allclose(posed_len, rest_len, atol=1e-9)
    # A point bound rigidly to one joint moves exactly as that joint's frame does.
    j = sk.joint_names.index("lowerarm01_L")
    point = sk.rest_world[j, :3, 3] + np.array([0.01, 0.02, -0.03])
    local = np.linalg.inv(sk.rest_world[j]) @ np.append(point, 1.0)
    moved = skin_points(point[None], np.array([[j]]), np.array([[1.0]], dtype=np.float32), sk, world)[0]
    np.testing.assert_allclose(moved, (world[j] @ local)[:3], atol=1e-9)


def test_arms_down_pose_lowers_the_arms_smoothly(adult):
    wrists = []
    for amount in (0.0, 0.5, 1.0):
        world = pose_skeleton(adult.skeleton, arms_down_pose(adult, amount))
        wrists.append(world[adult.skeleton.joint_names.index("wrist_L"), :3, 3])
    assert wrists[0][1] < adult.landmarks["wrist_left"][1] + 1e-9
    assert wrists[2][1] < wrists[1][1] < wrists[0][1]  # lower
    assert wrists[2][0] < wrists[1][0] < wrists[0][0]  # closer to the body
    shoulder = adult.landmarks["shoulder_joint_left"]
    arm = wrists[2] - shoulder
    assert np.degrees(np.arctan2(arm[0], -arm[1])) == pytest.approx(12.0, abs=0.5)
    posed = pose_body(adult, arms_down_pose(adult, 1.0))
    assert posed[:, 1].min() == pytest.approx(adult.vertices[:, 1].min(), abs=1e-6)  # legs untouched
    with pytest.raises(InvalidParameterError):
        arms_down_pose(adult, 1.5)


def test_arms_down_keeps_forearms_and_hands_out_of_a_heavy_torso():
    """Winding numbers (libigl) of the posed forearm/hand vertices against the rest body without arms."""
    import igl

    from tailor_warp.joints import dominant_in, subtree

    body = build_body(BodySpec(phenotypes={"gender": 0.0, "weight": 1.0, "muscle": 1.0}))
    sk = body.skeleton
    arms = dominant_in(body.skin_joints, subtree(sk, "upperarm01_L") | subtree(sk, "upperarm01_R"))
    forearms = dominant_in(body.skin_joints, subtree(sk, "lowerarm01_L") | subtree(sk, "lowerarm01_R"))
    torso_faces = body.faces[~arms[body.faces].any(axis=1)]
    posed = pose_body(body, arms_down_pose(body, 1.0))
    winding = igl.fast_winding_number(body.vertices, torso_faces, posed[forearms])
    assert np.abs(winding).max() < 0.5


def test_transfer_skin_weights_blends_the_closest_triangle(adult):
    from tailor_warp.body import transfer_skin_weights

    rng = np.random.default_rng(1)
    faces = rng.integers(0, len(adult.faces), 300)
    corners = adult.vertices[adult.faces[faces]]
    bary = rng.dirichlet([2.0, 2.0, 2.0], size=len(faces))
    on_surface = np.einsum("nk,nkd->nd", bary, corners)
    # Brute force: the dense weight rows of the three corners, blended by the barycentrics.
    dense = np.zeros((len(adult.vertices), len(adult.skeleton.joint_names)))
    np.put_along_axis(dense, adult.skin_joints, adult.skin_weights.astype(np.float64), axis=1)
    expected = np.einsum("nk,nkj->nj", bary, dense[adult.faces[faces]])
    joints, weights = transfer_skin_weights(adult, on_surface, influences=27)  # 3 corners x 9: nothing dropped
    got = np.zeros_like(expected)
    np.put_along_axis(got, joints, weights.astype(np.float64), axis=1)
    np.testing.assert_allclose(got, expected / expected.sum(axis=1, keepdims=True), atol=1e-5)
    joints4, weights4 = transfer_skin_weights(adult, on_surface)
    assert joints4.shape == (len(faces), 4)
    np.testing.assert_allclose(weights4.sum(axis=1), 1.0, atol=1e-6)
    with pytest.raises(InvalidParameterError):
        transfer_skin_weights(adult, np.array([[np.nan, 0.0, 0.0]]))
