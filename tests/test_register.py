"""Registration of foreign garments, on garments of three origins built here (none is one of our
templates exported back; each has its own topology and resolution):

- ``tpose_shirt``: a T-pose shirt modelled as a coarse quad cage (an octagonal torso tube with two
  square sleeves extruded from its sides, open at the neck, hem and cuffs), smoothed by three
  rounds of Loop subdivision (trimesh), written as an OBJ in centimetres with Z up (Blender's
  frame, front -Y), the way a modelling program exports it;
- ``game_skirt``: a flared skirt as a game asset is made, a quad-grid cone from the waist to above
  the knee with alternating diagonals, written as USD in centimetres, offset from the origin;
- ``pattern_skirt``: a two-panel skirt as a pattern-based tool exports it: each panel a grid whose
  UVs are its flat pattern in millimetres (arc length round the body, length down the panel),
  wrapped round the body, written as glTF (trimesh) with the seam vertices doubled per panel.

What the importer must find (units, up axis, the openings, the arm angle, the pattern) is known here
independently of it. ``python tests/test_register.py DIR`` writes the three files into DIR. The fast tests register and fit one garment on one body for a few iterations;
the 3 x 5 acceptance matrix (each garment on five contrasting bodies, READY in simcheck) is slow.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tailor_warp.spec import BodySpec

CM = 100.0


@pytest.fixture(scope="module")
def body():
    from tailor_warp.body import build_body

    return build_body()


# ----------------------------------------------------------------------------- the foreign garments

def tpose_shirt() -> tuple[np.ndarray, np.ndarray]:
    """(vertices m, Y up, facing +Z; triangles) of a T-pose shirt (see the module docstring)."""
    import trimesh

    angles = np.radians(22.5 + 45.0 * np.arange(8))  # from +X toward +Z: faces 7-0 and 3-4 are the sides
    levels = [(0.78, 0.19, 0.15), (1.02, 0.18, 0.14), (1.24, 0.19, 0.14), (1.42, 0.19, 0.13), (1.47, 0.08, 0.07)]
    rings = [np.stack([rx * np.cos(angles), np.full(8, y), rz * np.sin(angles)], 1) for y, rx, rz in levels]
    vertices = list(np.concatenate(rings))
    ring = lambda i, k: 8 * i + k % 8
    quads = [[ring(i, k), ring(i + 1, k), ring(i + 1, k + 1), ring(i, k + 1)] for i in range(4) for k in range(8)
             if not (i == 2 and k in (7, 3))]  # the side faces between armpit and shoulder open into the sleeves
    for side, (k0, k1) in ((1.0, (7, 0)), (-1.0, (4, 3))):
        corners = [ring(2, k0), ring(2, k1), ring(3, k1), ring(3, k0)]
        previous = corners
        for x, half_h, half_d in ((0.27, 0.075, 0.055), (0.37, 0.068, 0.052), (0.47, 0.062, 0.05)):
            start = len(vertices)
            vertices += [[side * x, 1.33 - half_h, -half_d], [side * x, 1.33 - half_h, half_d],
                         [side * x, 1.33 + half_h, half_d], [side * x, 1.33 + half_h, -half_d]]
            current = list(range(start, start + 4))
            quads += [[previous[m], current[m], current[(m + 1) % 4], previous[(m + 1) % 4]] for m in range(4)]
            previous = current
    quads = np.array(quads)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    mesh = trimesh.Trimesh(np.array(vertices), tris, process=False)
    trimesh.repair.fix_winding(mesh)
    v, f = trimesh.remesh.subdivide_loop(mesh.vertices, mesh.faces, iterations=3)
    return np.asarray(v), np.asarray(f)


def _cone_grid(radii: np.ndarray, heights: np.ndarray, segments: int) -> tuple[np.ndarray, np.ndarray]:
    """A tube of ``len(radii)`` rings (Y up, centred on the Y axis), quads split on alternating diagonals."""
    theta = 2 * np.pi * np.arange(segments) / segments
    v = np.concatenate([np.stack([r * np.sin(theta), np.full(segments, y), r * np.cos(theta) + 0.01], 1)
                        for r, y in zip(radii, heights)])
    faces = []
    for i in range(len(radii) - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            faces += [[a, c, b], [b, c, d]] if (i + j) % 2 else [[a, c, d], [a, d, b]]
    return v, np.array(faces)


def game_skirt(body) -> tuple[np.ndarray, np.ndarray]:
    """(vertices m, Y up; triangles) of a flared skirt from the waist to above the knee, 36 segments."""
    m = body.measurements
    waist_r = (m["waist_circumference"] + 0.02) / (2 * np.pi)
    hip_r = (m["hip_circumference"] + 0.08) / (2 * np.pi)
    heights = np.linspace(m["waist_height"] + 0.01, m["knee_height"] + 0.12, 14)
    radii = np.interp(heights, [m["knee_height"] + 0.12, m["hip_height"], m["waist_height"] + 0.01], [hip_r + 0.08, hip_r, waist_r])
    return _cone_grid(radii, heights, 36)


def pattern_skirt(body) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices m with the side seams doubled, triangles, UVs in millimetres) of a two-panel skirt:
    each panel's UVs are its flat pattern (arc length round the body, length down the panel)."""
    m = body.measurements
    rows, columns = 16, 20
    heights = np.linspace(m["waist_height"] + 0.01, m["knee_height"] + 0.05, rows)
    girth = np.interp(heights, [m["knee_height"], m["hip_height"], m["waist_height"]],
                      [m["hip_circumference"] + 0.14, m["hip_circumference"] + 0.06, m["waist_circumference"] + 0.02])
    radius = girth / (2 * np.pi)
    down = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(heights), np.diff(radius)))])  # along the panel
    vertices, uvs, faces = [], [], []
    for panel, (a0, u0) in enumerate(((0.0, 0.0), (np.pi, 1.0))):  # front (+Z) then back; back pattern 1 m aside
        start = len(vertices)
        for i in range(rows):
            phi = a0 + np.pi * np.arange(columns + 1) / columns  # from the +X seam round to the -X seam
            vertices += np.stack([radius[i] * np.cos(phi), np.full(columns + 1, heights[i]), radius[i] * np.sin(phi) + 0.01], 1).tolist()
            arc = 0.5 * girth[i] * (np.arange(columns + 1) / columns - 0.5)
            uvs += np.stack([u0 + arc, -down[i] * np.ones(columns + 1)], 1).tolist()
        for i in range(rows - 1):
            for j in range(columns):
                a = start + i * (columns + 1) + j
                faces += [[a, a + 1, a + columns + 2], [a, a + columns + 2, a + columns + 1]]
    return np.array(vertices), np.array(faces), np.array(uvs) * 1000.0


def write_obj(path, vertices, faces):
    path.write_text("\n".join([f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vertices] +
                              ["f " + " ".join(str(k + 1) for k in f) for f in faces]) + "\n")
    return path


def write_usd(path, vertices, faces, meters_per_unit: float, offset):
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageMetersPerUnit(stage, meters_per_unit)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    xform = UsdGeom.Xform.Define(stage, "/Asset")
    xform.AddTranslateOp().Set(Gf.Vec3d(*offset))
    mesh = UsdGeom.Mesh.Define(stage, "/Asset/Skirt")
    mesh.CreatePointsAttr([tuple(map(float, p)) for p in vertices])
    mesh.CreateFaceVertexCountsAttr([3] * len(faces))
    mesh.CreateFaceVertexIndicesAttr(np.asarray(faces).ravel().tolist())
    stage.Save()
    return path


def write_gltf(path, vertices, faces, uv):
    import trimesh

    visual = trimesh.visual.TextureVisuals(uv=uv)
    trimesh.Trimesh(vertices, faces, visual=visual, process=False).export(path)
    return path


def foreign_files(folder, body) -> dict[str, tuple]:
    """The three garments written as their programs would: name -> (path, category)."""
    shirt_v, shirt_f = tpose_shirt()
    z_up = np.stack([shirt_v[:, 0], -shirt_v[:, 2], shirt_v[:, 1]], 1) * CM  # Blender: Z up, front -Y
    skirt_v, skirt_f = game_skirt(body)
    panel_v, panel_f, panel_uv = pattern_skirt(body)
    return {
        "tpose_shirt": (write_obj(folder / "shirt.obj", z_up, shirt_f), "upper"),
        "game_skirt": (write_usd(folder / "skirt.usda", skirt_v * CM, skirt_f, 0.01, (55.0, 20.0, -30.0)), "lower"),
        "pattern_skirt": (write_gltf(folder / "panels.glb", panel_v, panel_f, panel_uv), "lower"),
    }


# ----------------------------------------------------------------------------- registration

def test_openings_are_the_boundary_loops_named_by_place():
    from tailor_warp.garments.register import labelled_openings, openings

    v, f = tpose_shirt()
    loops = openings(f)
    assert len(loops) == 4  # neck, hem and two cuffs, by construction
    named = labelled_openings(v, loops, "upper")
    assert sorted(named) == ["cuff_left", "cuff_right", "hem", "neck"]
    assert v[named["cuff_left"][0], 0].mean() > 0.4 and v[named["cuff_right"][0], 0].mean() < -0.4


def _distance_to_segment(p, a, b) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_t_pose_sleeves_are_turned_onto_the_body_arms(body):
    import igl

    from tailor_warp.garments.register import registered

    v, f = tpose_shirt()
    placed, named = registered(v + np.array([0.3, -0.2, 0.5]), f, body, "upper")
    lm = body.landmarks
    for side in ("left", "right"):
        cuff = placed[named[f"cuff_{side}"][0]].mean(0)
        bones = [np.asarray(lm[f"{k}_{side}"]) for k in ("shoulder_joint", "elbow", "wrist")]
        off_arm = min(_distance_to_segment(cuff, a, b) for a, b in itertools.pairwise(bones))
        assert off_arm < 0.04, (side, off_arm)  # the cuff now hangs on the arm, not out to the side
    assert np.degrees(igl.internal_angles(placed, f)).min() >= 15.0  # the underarms blend without slivers
    neck = placed[named["neck"][0]].mean(0)
    assert abs(neck[0]) < 1e-9 and neck[1] == pytest.approx(body.measurements["neck_base_height"], abs=1e-9)
    assert placed[:, 0].mean() == pytest.approx(0.0, abs=0.01)  # centred on the body whatever the offset


def test_pattern_uvs_are_kept_and_an_atlas_is_not_taken_for_one(body):
    import xatlas

    from tailor_warp.garments.register import sewing_pattern

    v, f, uv = pattern_skirt(body)
    found = sewing_pattern(v, f, uv, f)
    assert found is not None and found.meters_per_uv == 0.001 and len(found.panels) == 2
    # the file's millimetres as meters, each panel laid as seen from outside (u mirrored where the
    # file's panels are wound the other way than their faces)
    np.testing.assert_allclose(found.uv_m[:, 1], uv[:, 1] / 1000.0)
    np.testing.assert_allclose(np.abs(found.uv_m[:, 0]), np.abs(uv[:, 0]) / 1000.0)
    _, indices, atlas = xatlas.parametrize(v.astype(np.float32), f.astype(np.uint32))
    assert sewing_pattern(v, f, atlas, indices.astype(np.int64)) is None


def test_mirror_partners_are_found_about_the_garments_own_plane(body):
    """The pattern skirt is built mirror symmetric about x = 0; moved 55 cm aside, every vertex's
    partner is still the one at its mirror image about the garment's own mid-plane (brute force
    here), and a vertex moved 1 cm off its mirror image, and its partner, have none."""
    from tailor_warp.garments.register import mirror_partners

    v, _, _ = pattern_skirt(body)
    v = np.unique(np.round(v, 9), axis=0) + [0.55, 0.0, 0.0]  # the seams' doubled vertices welded, as the importer does
    reflected = v * [-1.0, 1.0, 1.0] + [1.1, 0.0, 0.0]
    nearest = np.linalg.norm(reflected[:, None] - v[None], axis=2).argmin(axis=1)
    found = mirror_partners(v)
    assert (found >= 0).all() and (found == nearest).all()
    moved = np.flatnonzero(np.abs(v[:, 0] - 0.55) > 0.05)[0]
    v[moved, 2] += 0.01
    found = mirror_partners(v)
    assert found[moved] == -1 and found[nearest[moved]] == -1 and (found >= 0).sum() == len(v) - 2


def test_the_retarget_smooths_displacements_and_leaves_a_shift_alone():
    """(I + w L) d' = d: a uniform shift (L of a constant is 0) comes through unchanged; a
    one-vertex spike is spread over its neighbours."""
    from tailor_warp.garments.retarget import smoothed_displacement

    v, f = tpose_shirt()
    shift = np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(smoothed_displacement(v, v + shift, f), v + shift, atol=1e-12)
    spiked = v.copy()
    spiked[100, 2] += 0.01
    out = smoothed_displacement(v, spiked, f) - v
    ring = np.unique(f[(f == 100).any(axis=1)])
    assert 0.0 < out[100, 2] < 0.01 and (out[ring[ring != 100], 2] > 0).all()


def test_only_exact_mirror_pairs_are_kept_symmetric_by_the_retarget():
    from tailor_warp.garments.retarget import exact_mirror_pairs
    from tailor_warp.types import Garment

    # 0 and 1 are exact mirror images; 2 and 3 only within 2 mm (an imported mesh's nearest
    # partners); 4 has no partner
    v = np.array([[0.1, 1.0, 0.0], [-0.1, 1.0, 0.0], [0.2, 1.1, 0.0], [-0.2, 1.1, 0.002], [0.3, 0.9, 0.1]])
    g = Garment(name="g", template="g", category="upper", vertices=v, faces=np.array([[0, 1, 2]]), uv=np.zeros((5, 2)),
                uv_faces=np.array([[0, 1, 2]]), panels=["g"], panel_of_face=np.zeros(1, np.int32), boundaries={},
                mirror=np.array([1, 0, 3, 2, -1]), skin_joints=np.zeros((5, 1), np.int32), skin_weights=np.ones((5, 1)))
    assert exact_mirror_pairs(g).tolist() == [True, True, False, False, False]


def _sphere_garment(radius: float, subdivisions: int):
    """A closed icosphere (x-mirror symmetric) as a one-panel garment, uv its own x and y."""
    import trimesh
    from scipy.spatial import cKDTree

    from tailor_warp.types import Garment

    s = trimesh.creation.icosphere(subdivisions, radius=radius)
    v, f = np.asarray(s.vertices, dtype=np.float64), np.asarray(s.faces, dtype=np.int32)
    gap, mirror = cKDTree(v).query(v * [-1.0, 1.0, 1.0])
    assert gap.max() < 1e-12
    return Garment(name="g", template="g", category="upper", vertices=v, faces=f, uv=v[:, :2].astype(np.float32),
                   uv_faces=f.copy(), panels=["g"], panel_of_face=np.zeros(len(f), np.int32), boundaries={},
                   mirror=mirror.astype(np.int32), skin_joints=np.zeros((len(v), 1), np.int32),
                   skin_weights=np.ones((len(v), 1), np.float32), pattern_uv=v[:, :2].copy())


def _dip(vertices, faces, centre_radius):
    """How far each triangle's inside comes closer to a sphere's centre than its corners [m],
    measured by libigl's point-triangle distance (not by the code under test)."""
    import igl

    out = np.empty(len(faces))
    for i, face in enumerate(faces):
        d, _, _ = igl.point_mesh_squared_distance(np.zeros((1, 3)), vertices, np.asarray([face], dtype=np.int64))
        out[i] = np.linalg.norm(vertices[face], axis=1).min() - np.sqrt(d[0])
    return out


def test_triangles_too_coarse_for_the_body_under_them_are_split_conforming_and_symmetric():
    """A coarse cloth sphere 4 mm round a 5 cm ball: its 3 cm triangles dip about 4 mm towards the
    ball, more than the drape's 3 mm contact keeps the corners off, so the ball would poke through
    their insides. Refined, every triangle dips under the limit (measured by libigl), the mesh is
    still closed and consistently wound (trimesh), every new point has its mirror image, UVs and
    pattern are split with the faces, and a fine enough mesh is left alone."""
    import trimesh
    from scipy.spatial import cKDTree

    from tailor_warp.garments.retarget import SAG_LIMIT, refined_for_body

    ball = trimesh.creation.icosphere(5, radius=0.05)
    body = type("Ball", (), {"vertices": np.asarray(ball.vertices), "faces": np.asarray(ball.faces, dtype=np.int32)})()
    coarse = _sphere_garment(0.054, 1)
    assert _dip(coarse.vertices, coarse.faces, 0.05).max() > 2 * SAG_LIMIT
    fine = refined_for_body(coarse, body)
    assert fine is not None and len(fine.faces) > len(coarse.faces)
    assert _dip(fine.vertices, fine.faces, 0.05).max() < SAG_LIMIT
    mesh = trimesh.Trimesh(fine.vertices, fine.faces, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    gap, _ = cKDTree(fine.vertices).query(fine.vertices * [-1.0, 1.0, 1.0])
    assert gap.max() < 1e-6  # the push-out runs in float32
    assert np.array_equal(fine.uv_faces, fine.faces) and len(fine.panel_of_face) == len(fine.faces)
    # uv and pattern were each vertex's x and y: split alike, they still are, up to the new points'
    # push-out from their chords onto the cloth's offset (under 5 mm here)
    np.testing.assert_allclose(fine.pattern_uv, fine.uv, atol=1e-6)
    np.testing.assert_allclose(fine.uv, fine.vertices[:, :2], atol=5e-3)
    np.testing.assert_allclose(fine.uv[: len(coarse.uv)], coarse.uv)
    assert refined_for_body(_sphere_garment(0.054, 4), body) is None


@pytest.fixture(scope="module")
def imported(body, tmp_path_factory):
    from tailor_warp.garments import import_garment

    folder = tmp_path_factory.mktemp("foreign")
    library = folder / "lib"
    return {name: import_garment(path, body, name, category=category, library_dir=library)
            for name, (path, category) in foreign_files(folder, body).items()}, library


def test_import_finds_units_axes_place_and_pattern(imported, body):
    garments, _ = imported
    shirt = garments["tpose_shirt"]
    height = float(np.ptp(shirt.vertices[:, 1]))
    assert 0.6 < height < 0.8  # centimetres read as such, Z up turned to Y up
    assert sorted(k for k in shirt.boundaries) == ["cuff_left", "cuff_right", "hem", "neck"]
    skirt = garments["game_skirt"]
    assert abs(skirt.vertices[:, 0].mean()) < 0.01  # the 55 cm offset is gone
    assert skirt.pattern_uv is None  # no UVs in the file: unwrapped, not a pattern
    panels = garments["pattern_skirt"]
    assert panels.pattern_uv is not None and len(panels.panels) == 2


def test_a_symmetric_foreign_garment_stays_its_own_mirror_image(imported):
    """The pattern skirt is modelled mirror symmetric; registered and relaxed onto a body that is not
    quite symmetric, it must stay so (every vertex within a millimetre of the mirrored garment), or
    its mirror map is incomplete and the fit falls back to the sample Chamfer, which pulled its hem
    up 32 cm."""
    from scipy.spatial import cKDTree

    for name in ("pattern_skirt", "game_skirt"):
        v = imported[0][name].vertices
        gap, _ = cKDTree(v * [-1.0, 1.0, 1.0]).query(v)
        assert gap.max() < 0.001, (name, gap.max())


def test_a_pattern_read_from_gltf_uvs_keeps_every_triangle_in_style3d(imported, body):
    """glTF's texture v runs downwards, so its panels arrive mirrored; Newton's Style3D builder drops
    every triangle whose pattern area is negative (and the drape then has no cloth at all)."""
    from tailor_warp.sim.drape import Cloth, DrapeSettings, build_model
    from tailor_warp.sim.simcheck import garment_fabric, garment_pattern

    panels = imported[0]["pattern_skirt"]
    cloth = Cloth(panels.name, panels.vertices, panels.faces, garment_fabric(panels, None), pattern=garment_pattern(panels))
    model = build_model(body.vertices, body.faces, [cloth], DrapeSettings(frames=55), "cpu")[0]
    assert model.tri_count == len(panels.faces)


def test_foreign_shirt_fits_the_body_at_a_light_setting(imported, body):
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.spec import GarmentSpec

    garments, _ = imported
    shirt = garments["tpose_shirt"]
    fitted, report = fit_garment(shirt, body, GarmentSpec(category="upper", template="tpose_shirt"),
                                 settings=FitSettings(iterations=300, samples=3000))
    assert report.passed, report.failures()  # penetration, symmetry and angles, by the verdict's own code
    # asked for no length, an imported garment keeps its hem and cuffs where they were modelled
    # (measured here on the vertices; without a target the regularisers had shortened it)
    assert {t.kind for t in report.targets} == {"hem_height", "sleeve_end"}
    for label in ("hem", "cuff_left", "cuff_right"):
        ring = np.concatenate(shirt.boundaries[label])
        moved = np.linalg.norm(fitted.vertices[ring].mean(0) - shirt.vertices[ring].mean(0))
        assert moved < 0.015, (label, moved)


@pytest.mark.parametrize("body_name", ["tall slim", "older female"])
def test_symmetric_foreign_garments_stay_their_own_mirror_image_on_other_bodies(imported, body_name):
    """Retargeted (and refined where the body needs it), the two skirts must still be their own
    mirror images vertex for vertex, measured here with scipy: the fit's vertex L_sym needs it,
    and the sample Chamfer it otherwise falls back to shrank the pattern skirt 40 % in area."""
    from scipy.spatial import cKDTree

    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment

    target = build_body(BodySpec(**BODIES[body_name]))
    for name in ("pattern_skirt", "game_skirt"):
        v = build_garment(name, target, library_dirs=[imported[1]]).vertices
        gap, _ = cKDTree(v * [-1.0, 1.0, 1.0]).query(v)
        assert gap.max() < 0.001, (name, gap.max())


def test_the_t_pose_shirt_carried_to_a_muscular_body_has_no_slivers(imported):
    """Underarm vertices attach to the arm and to the torso; carried raw onto the muscular male they
    made 0.5 degree slivers (the fit then flipped faces there)."""
    import igl

    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment

    target = build_body(BodySpec(**BODIES["muscular male"]))
    shirt = build_garment("tpose_shirt", target, library_dirs=[imported[1]])
    assert np.degrees(igl.internal_angles(shirt.vertices, shirt.faces.astype(np.int64))).min() >= 15.0


BODIES = {
    "average": {},
    "tall slim": {"height_cm": 188.0, "phenotypes": {"weight": 0.25}},
    "short heavy": {"height_cm": 155.0, "phenotypes": {"weight": 0.85}},
    "muscular male": {"phenotypes": {"gender": 0.0, "muscle": 0.9}},
    "older female": {"age_years": 70.0, "phenotypes": {"gender": 1.0, "weight": 0.6}},
}


@pytest.mark.slow
@pytest.mark.parametrize("garment, body_name", list(itertools.product(("tpose_shirt", "game_skirt", "pattern_skirt"), BODIES)))
def test_foreign_garment_on_contrasting_bodies(imported, garment, body_name):
    """Acceptance: at most 0.1 % of samples 2 mm inside, symmetric within 5 mm, READY in simcheck,
    the garment fitted and settled as ``tailor fit`` delivers it."""
    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.garments import build_garment
    from tailor_warp.sim import simcheck
    from tailor_warp.sim.settle import settle
    from tailor_warp.spec import GarmentSpec

    _, library = imported
    target = build_body(BodySpec(**BODIES[body_name]))
    built = build_garment(garment, target, library_dirs=[library])
    fitted, report = fit_garment(built, target, GarmentSpec(category=built.category, template=garment), settings=FitSettings())
    checks = {c.name: c for c in report.checks}
    assert checks["penetration"].passed, checks["penetration"].line()
    assert checks["symmetry"].passed, checks["symmetry"].line()
    assert report.passed, report.failures()  # tailor fit settles only a fit that passed
    [settled], _ = settle(target, [fitted], progress=False)
    sim = simcheck(target, [settled], progress=False)
    assert sim.report.ready, sim.report.failures()


if __name__ == "__main__":  # write the three foreign garments for 'tailor templates import': python tests/test_register.py DIR
    import sys
    from pathlib import Path

    from tailor_warp.body import build_body

    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name, (path, category) in foreign_files(out, build_body()).items():
        print(name, category, path)


def test_legs_spread_apart_are_turned_onto_the_body_legs(body):
    """Trousers modelled with their legs spread 15 degrees further apart than the body's (each leg
    turned out about its hip joint, which the test knows): registration turns each leg back so that
    its hem hangs on the body's shin again, and the waist stays where it was put."""
    from scipy.spatial.transform import Rotation

    from tailor_warp.garments.build import build_garment
    from tailor_warp.garments.register import labelled_openings, openings, registered

    trousers = build_garment("trousers", body, edge_length=0.03, device="cpu")
    v, f = np.asarray(trousers.vertices, dtype=np.float64), np.asarray(trousers.faces)
    lm = body.landmarks
    spread = v.copy()
    for side in ("left", "right"):
        hip = np.asarray(lm[f"hip_{side}"])
        leg = (v[:, 1] < hip[1]) & (np.sign(v[:, 0]) == np.sign(hip[0]))
        turn = Rotation.from_rotvec([0.0, 0.0, np.radians(15.0) * np.sign(hip[0])])  # about +Z: out to its own side
        spread[leg] = turn.apply(v[leg] - hip) + hip
    named = labelled_openings(spread, openings(f), "lower")

    def off_leg(points, side):
        bones = [np.asarray(lm[f"{k}_{side}"]) for k in ("hip", "knee", "ankle")]
        return min(_distance_to_segment(points[named[f"hem_{side}"][0]].mean(0), a, b) for a, b in itertools.pairwise(bones))

    placed, _ = registered(spread, f, body, "lower")
    for side in ("left", "right"):
        assert off_leg(spread, side) > 0.12, side  # the spread hem is well off the body's leg ...
        assert off_leg(placed, side) < 0.04, side  # ... and registration brought it back onto it
