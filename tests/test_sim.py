"""simcheck: fabric mapping, strain and intersection measures against independent references,
READY on relaxed garments, NOT READY for the right reason on broken ones, drape.usdc playback.

Drapes here run 20-40 frames instead of the 2 s default: the synthetic hood settles by frame 30
(gravity ramps over 15), and the broken-garment checks fail on the mesh or within a few frames.
The three-body acceptance test at full template resolution is marked slow.
"""

from __future__ import annotations

import gc
import json
from dataclasses import replace

import igl
import numpy as np
import pytest
import warp as wp

from tailor_warp.bench.sim import capsule_surface
from tailor_warp.errors import InvalidParameterError
from tailor_warp.mesh import grain_strain, principal_stretches
from tailor_warp.sim import FABRICS, READY, DrapeSettings, fabric_named, simcheck
from tailor_warp.sim.drape import Cloth, drape
from tailor_warp.sim.fabrics import POISSON_RATIO, newton_cloth_params
from tailor_warp.sim.intersections import edge_crossings, layer_crossings
from tailor_warp.types import Body, Garment, Skeleton

FAST = DrapeSettings(frames=60)
# a few frames with a shortened settling rule: enough to see a broken garment fail, too short to
# certify one (full_gravity_frames then fails too, which these tests do not look at)
SHORT = DrapeSettings(frames=20, gravity_ramp_frames=5, min_full_gravity_frames=5, settle_frames=5, verify_frames=5)


def synthetic_body(spacing: float = 0.02) -> Body:
    """A closed capsule "body" (radius 15 cm, y 0.3-1.45 m) with a one-joint skeleton."""
    v, f = capsule_surface(0.15, 0.3, 1.45, spacing)
    n = len(v)
    skeleton = Skeleton(["root"], np.array([-1]), np.eye(4)[None])
    return Body(v, f, np.zeros((1, 2), np.float32), np.zeros_like(f), skeleton, np.zeros((n, 1), np.int32),
                np.ones((n, 1), np.float32), {}, np.zeros(0, np.int32), {}, {})


def hood(spacing: float = 0.02, name: str = "hood", fabric: str = "cotton") -> Garment:
    """A capsule-topped tube 1 cm outside the body's top, open at y = 0.9 (a relaxed garment)."""
    v, f = capsule_surface(0.16, 0.3, 1.46, spacing, bottom=0.9)
    n = len(v)
    return Garment(name, "synthetic_hood", "upper", v, f, np.zeros((1, 2), np.float32), np.zeros_like(f), ["hood"],
                   np.zeros(len(f), np.int32), {}, -np.ones(n, np.int32), np.zeros((n, 1), np.int32),
                   np.ones((n, 1), np.float32), fabric=fabric)


def failed_names(result, garment: str = "hood") -> set[str]:
    return {c.name for c in result.report.garment(garment).failed}


# --- fabrics -------------------------------------------------------------------------------------

def test_fabric_presets_are_physical_and_map_to_the_isotropic_modulus():
    assert {"cotton", "denim", "silk", "knit", "leather", "wool"} <= set(FABRICS)
    for fab in FABRICS.values():
        assert 0.03 < fab.density < 1.5 and fab.stretch > fab.shear > 0 and 0 < fab.friction < 1
        p = newton_cloth_params(fab, 0.01)
        mu, lam = p["tri_ke"], p["tri_ka"]
        # plane-stress identities: Young's modulus and Poisson ratio back from the Lame pair
        assert 4 * mu * (mu + lam) / (2 * mu + lam) == pytest.approx(fab.stretch, rel=1e-9)
        assert lam / (2 * mu + lam) == pytest.approx(POISSON_RATIO, rel=1e-9)
        assert p["edge_ke"] == pytest.approx(fab.bend / 0.01)
    assert FABRICS["denim"].density > FABRICS["cotton"].density > FABRICS["silk"].density
    with pytest.raises(InvalidParameterError, match="denim"):
        fabric_named("denimm")


# --- measures against independent references -----------------------------------------------------

def test_principal_stretches_are_those_of_a_known_deformation():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 0.5, size=(60, 2))
    from scipy.spatial import Delaunay

    f = Delaunay(xy).simplices.astype(np.int32)
    v = np.column_stack([xy, np.zeros(len(xy))])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    assert np.allclose(principal_stretches(v[f], (v @ q.T + 0.3)[f]), 1.0, atol=1e-9)  # rigid motion: no strain
    # a uniform in-plane deformation diag(1.2, 0.9) stretches every triangle by 1.2 at most and 0.9 at least
    deformed = (v * np.array([1.2, 0.9, 1.0])) @ q.T
    assert np.allclose(principal_stretches(v[f], deformed[f]), [1.2, 0.9], atol=1e-9)
    # against the edge lengths: no edge of a triangle can stretch more than its largest stretch
    edges = np.linalg.norm(deformed[f] - np.roll(deformed[f], 1, 1), axis=2) / np.linalg.norm(v[f] - np.roll(v[f], 1, 1), axis=2)
    assert (edges <= 1.2 + 1e-9).all()


def test_grain_strain_tells_shear_from_stretch():
    """Known deformations of a pattern patch: a simple shear by angle g leaves the length of the
    weft, while its principal stretches are the analytic sqrt(1 + t^2 / 4) +- t / 2
    (t = tan g); a stretch along the grain shows as grain stretch alone."""
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(1)
    uv = rng.uniform(0, 0.4, size=(50, 2))
    f = Delaunay(uv).simplices
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    flat = np.column_stack([uv, np.zeros(len(uv))])
    angle = np.radians(4.0)
    sheared = np.column_stack([uv[:, 0] + np.tan(angle) * uv[:, 1], uv[:, 1], np.zeros(len(uv))]) @ q.T
    weft, grain, shear = grain_strain(uv[f], sheared[f])
    t = np.tan(angle)
    np.testing.assert_allclose(principal_stretches(flat[f], sheared[f]), np.broadcast_to(
        [np.sqrt(1 + t * t / 4) + t / 2, np.sqrt(1 + t * t / 4) - t / 2], (len(f), 2)), atol=1e-9)
    np.testing.assert_allclose(weft, 0.0, atol=1e-9)  # x' = x: the weft keeps its length
    np.testing.assert_allclose(grain, 1 / np.cos(angle) - 1, atol=1e-9)  # the grain leans over by the angle
    np.testing.assert_allclose(shear, 4.0, atol=1e-9)
    stretched = (flat * [1.0, 1.03, 1.0]) @ q.T
    weft, grain, shear = grain_strain(uv[f], stretched[f])
    np.testing.assert_allclose([weft.max(), grain.min(), grain.max(), shear.max()], [0.0, 0.03, 0.03, 0.0], atol=1e-9)


def _brute_force_crossings(points, edges, sv, sf, same):
    """Segment-triangle crossings by solving p + t d = a + u e1 + v e2 for every pair."""
    out = np.zeros(len(edges), int)
    for k, (i, j) in enumerate(edges):
        p, d = points[i], points[j] - points[i]
        for tri in sf:
            if same and (i in tri or j in tri):
                continue
            a, b, c = sv[tri]
            m = np.column_stack([-d, b - a, c - a])
            if abs(np.linalg.det(m)) < 1e-14:
                continue
            t, u, w = np.linalg.solve(m, p - a)
            out[k] += (0 <= t <= 1) and u >= 0 and w >= 0 and u + w <= 1
    return out


def test_edge_crossings_match_brute_force():
    rng = np.random.default_rng(3)
    sv, sf = capsule_surface(0.1, 0.0, 0.4, 0.06)
    pts = rng.uniform(-0.15, 0.45, size=(40, 3)) * np.array([1, 1, 1])
    edges = rng.integers(0, 40, size=(60, 2))
    edges = edges[edges[:, 0] != edges[:, 1]]
    got = edge_crossings(pts, edges, sv, sf, same_mesh=False)
    assert got.sum() > 5 and np.array_equal(got, _brute_force_crossings(pts, edges, sv, sf, False))
    # a mesh against itself: a folded sheet whose flap passes through it
    v, f = capsule_surface(0.1, 0.0, 0.4, 0.06, bottom=0.15)
    v = v.copy()
    band = v[:, 1] < 0.22
    v[band, 0] *= -0.3  # pulls one side of the lower band through the other
    v += rng.normal(scale=2e-3, size=v.shape)  # off the degenerate edge-on-edge configurations
    e = igl.edges(f)
    got = edge_crossings(v, e, v, f, same_mesh=True)
    assert np.array_equal(got, _brute_force_crossings(v, e, v, f, True))


def test_layer_crossings_count_edges_through_any_other_garment():
    rng = np.random.default_rng(5)
    tube, tube_f = capsule_surface(0.1, 0.0, 0.4, 0.05, bottom=0.1)
    tube = tube + rng.normal(scale=2e-3, size=tube.shape)
    # two other "garments": a wider and a narrower tube, tilted so the first crosses each of them
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.5), -np.sin(0.5)], [0.0, np.sin(0.5), np.cos(0.5)]])
    others = [(v @ tilt.T + [0.0, 0.05, 0.0], f) for v, f in (capsule_surface(r, 0.0, 0.4, 0.06, bottom=0.1) for r in (0.12, 0.08))]
    e = igl.edges(tube_f)
    per_mesh = sum(_brute_force_crossings(tube, e, v, f, False) for v, f in others)
    expected = int(np.count_nonzero(per_mesh))
    assert expected > 5 and layer_crossings(tube, tube_f, others) == expected
    assert layer_crossings(tube, tube_f, []) == 0


# --- READY and NOT READY -------------------------------------------------------------------------

def test_relaxed_synthetic_garment_is_ready_and_settles_on_the_body():
    result = simcheck(synthetic_body(), [hood()], settings=FAST, progress=False)
    report = result.report
    assert report.verdict == READY, report.failures()
    g = report.garment("hood")
    assert g.check("penetration_depth").value <= 0.005 and g.check("body_crossings").value == 0
    top = result.positions["hood"][:, :, 1].max(axis=1)
    # it fell the 1 cm gap less the particle radius onto the dome (1.45 m + 3 mm) and stayed
    assert top[0] == pytest.approx(1.46, abs=1e-4) and top[-1] == pytest.approx(1.453, abs=1.5e-3)
    # it settled after 30 frames at full gravity, then ran verify_frames more, and stopped
    assert report.settled_frame >= FAST.gravity_ramp_frames + FAST.min_full_gravity_frames
    assert report.frames == report.settled_frame + FAST.verify_frames < FAST.frames
    step = np.linalg.norm(np.diff(result.positions["hood"][report.settled_frame :], axis=0), axis=2)
    assert (100.0 * (step > 3e-4).mean(axis=1) <= 1.5).all()
    assert json.loads(json.dumps(report.to_dict()))["verdict"] == READY


def test_drape_leaves_the_garbage_collector_as_it_found_it():
    """The drape pauses Python's collector over Newton's set-up; a caller's choice survives it either way."""
    g = hood()
    cloth = Cloth(g.name, g.vertices, g.faces, fabric_named("cotton"))
    was = gc.isenabled()
    try:
        for enabled in (False, True):
            (gc.enable if enabled else gc.disable)()
            drape(synthetic_body().vertices, synthetic_body().faces, [cloth], replace(SHORT, frames=15), progress=False)
            assert gc.isenabled() is enabled
    finally:
        (gc.enable if was else gc.disable)()


@pytest.mark.skipif(not wp.is_cuda_available(), reason="needs a CUDA device")
def test_cuda_graph_replay_drapes_as_eager_launches_do():
    body, g = synthetic_body(), hood()
    cloth = [Cloth("hood", g.vertices, g.faces, fabric_named("cotton"))]
    settings = replace(FAST, stop_when_settled=False)
    replayed = drape(body.vertices, body.faces, cloth, settings, device="cuda:0", progress=False)
    eager = drape(body.vertices, body.faces, cloth, replace(settings, cuda_graph=False), device="cuda:0", progress=False)
    assert replayed.frames == eager.frames == FAST.frames
    # the same launches in the same order; only atomics' summation order differs, which contact
    # grows to about 0.1 mm over 40 frames (0.13 mm on an H100)
    assert np.abs(replayed.positions[0] - eager.positions[0]).max() < 1e-3
    assert replayed.positions[0][-1, :, 1].max() == pytest.approx(1.453, abs=1.5e-3)  # fell onto the dome


@pytest.fixture(scope="module")
def two_layers():
    """A hood draped with a second one 1.5 cm outside it."""
    inner = hood(name="inner")
    v, f = capsule_surface(0.175, 0.3, 1.475, 0.02, bottom=1.0)  # 1.5 cm outside the inner layer
    outer = replace(inner, name="outer", vertices=v, faces=f, panel_of_face=np.zeros(len(f), np.int32),
                    mirror=-np.ones(len(v), np.int32), skin_joints=np.zeros((len(v), 1), np.int32), skin_weights=np.ones((len(v), 1), np.float32),
                    uv_faces=np.zeros_like(f))
    return simcheck(synthetic_body(), [inner, outer], settings=FAST, progress=False)


def test_two_layers_drape_together_without_crossing(two_layers):
    for name in ("inner", "outer"):
        g = two_layers.report.garment(name)
        assert g.check("layer_crossings").value == 0 and g.metrics["rest_layer_crossings"] == 0
    # the outer layer came to rest on the inner one (its top 3 mm radius + 3 mm off the inner top)
    assert two_layers.positions["outer"][-1][:, 1].max() > two_layers.positions["inner"][-1][:, 1].max() + 0.003


@pytest.mark.xfail(strict=True, reason="the outer layer lands on the inner one at 0.5 m/s and Style3D's self-contact throws "
                   "it up about 20 cm (benchmarks/README.md, 'Style3D's solve did not converge'); it hid while the solve held "
                   "every garment in place")
def test_two_layers_settle_ready(two_layers):
    assert two_layers.report.verdict == READY, two_layers.report.failures()


def test_garment_pushed_into_the_body_is_not_ready():
    g = hood()
    g = replace(g, vertices=g.vertices - np.array([0.0, 0.0, 0.03]))  # back wall 2 cm inside the body
    result = simcheck(synthetic_body(), [g], settings=SHORT, progress=False)
    failed = failed_names(result)
    assert "rest_penetration_depth" in failed
    assert result.report.garment("hood").check("rest_penetration_depth").value == pytest.approx(0.02, abs=2e-3)
    # the contact pushes the cloth back out within the drape, so the fitted shape is what fails
    assert result.report.verdict != READY


def test_folded_self_intersecting_garment_is_not_ready():
    g = hood()
    v = g.vertices.copy()
    fold = 1.0
    band = v[:, 1] < fold  # the lowest 10 cm fold up and inwards, through the garment's own wall
    depth = fold - v[band, 1]
    r = np.linalg.norm(v[band][:, [0, 2]], axis=1)
    scale = (0.16 + 0.008 - 0.012 * depth / 0.1) / r
    v[band, 0] *= scale
    v[band, 2] *= scale
    v[band, 1] = fold + depth
    result = simcheck(synthetic_body(), [replace(g, vertices=v)], settings=replace(SHORT, frames=15), progress=False)
    assert "rest_self_intersections" in failed_names(result)
    assert result.report.garment("hood").check("rest_self_intersections").value > 10


def test_non_manifold_edge_is_not_ready_and_not_simulated():
    g = hood()
    a, b = g.faces[0, 0], g.faces[0, 1]
    v = np.vstack([g.vertices, g.vertices[[a, b]].mean(axis=0) + [0.0, 0.0, 0.02]])
    f = np.vstack([g.faces, [[a, b, len(g.vertices)]]])  # a fin: a third triangle on edge (a, b)
    g = replace(g, vertices=v, faces=f, panel_of_face=np.zeros(len(f), np.int32), mirror=-np.ones(len(v), np.int32))
    result = simcheck(synthetic_body(), [g], settings=FAST, progress=False)
    report = result.report.garment("hood")
    assert "non_manifold_edges" in failed_names(result) and report.check("non_manifold_edges").value == 1
    assert not report.simulated and result.report.verdict != READY and not result.positions


def test_degenerate_triangles_are_not_ready():
    g = hood()
    v = g.vertices.copy()
    a, b, c = g.faces[len(g.faces) // 2]
    v[c] = 0.5 * (v[a] + v[b])  # the triangle collapses onto its edge (a, b)
    result = simcheck(synthetic_body(), [replace(g, vertices=v)], settings=FAST, progress=False)
    report = result.report.garment("hood")
    assert {"degenerate_triangles", "newton_mesh_issues"} <= failed_names(result)
    assert report.check("degenerate_triangles").value >= 1 and not report.simulated


def test_exploding_contact_stiffness_is_detected():
    # Newton's cloth solvers shrug off huge membrane stiffness (1e13 N/m stays put); what blows up
    # is a huge contact stiffness with one substep against cloth that starts deep in the body
    g = hood(spacing=0.03)
    g = replace(g, vertices=g.vertices - np.array([0.0, 0.0, 0.04]))
    boom = replace(SHORT, frames=15, contact_ke=1e9, substeps=1, iterations=1)
    result = simcheck(synthetic_body(0.03), [g], settings=boom, progress=False)
    assert "max_speed" in failed_names(result)
    assert result.report.garment("hood").check("max_speed").value > 5.0


def test_bad_inputs_raise_tailor_errors():
    with pytest.raises(InvalidParameterError, match="fabric"):
        simcheck(synthetic_body(), [hood()], fabric="tweed", settings=FAST, progress=False)
    with pytest.raises(InvalidParameterError, match="substeps"):
        DrapeSettings(substeps=0)
    with pytest.raises(InvalidParameterError, match="solver"):
        DrapeSettings(solver="pbd")
    g = hood()
    bad = g.vertices.copy()
    bad[3] = np.nan
    from tailor_warp.errors import InvalidMeshError

    with pytest.raises(InvalidMeshError, match="NaN"):
        simcheck(synthetic_body(), [replace(g, vertices=bad)], settings=FAST, progress=False)
