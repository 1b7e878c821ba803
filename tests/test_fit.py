"""Fit stage: targets, cylinders, measurements and report figures against independent arithmetic,
and fits of a tube skirt built here (exact geometry known) on a real Anny body."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree

from tailor_warp.errors import InvalidMeshError, InvalidParameterError
from tailor_warp.fit import FitSettings, blocking_cylinders, fit_garment, fit_garments, normalization, resolve_targets
from tailor_warp.fit.measure import GarmentMeasures, MeasureGuidance, _arc_position
from tailor_warp.fit.report import (
    flipped_faces,
    folded_faces,
    inside_cylinders,
    mirror_error_mm,
)
from tailor_warp.fit.verdict import min_corner_deg
from tailor_warp.kernels import body_mesh
from tailor_warp.mesh import edge_face_pairs
from tailor_warp.spec import GarmentSpec
from tailor_warp.types import Garment


@pytest.fixture(scope="module")
def body():
    from tailor_warp.body import build_body

    return build_body()


@pytest.fixture(scope="module")
def body_bvh(body):
    return body_mesh(body.vertices, body.faces)


def tube(top: float, bottom: float, top_radii: tuple[float, float], bottom_radii: tuple[float, float],
         z: float = 0.014, segments: int = 64, rings: int = 30, category: str = "lower") -> Garment:
    """An elliptic tube (a plain skirt) with its waist and hem loops; rings alternate half a step."""
    ys = np.linspace(top, bottom, rings)
    rows = []
    for i, y in enumerate(ys):
        f = i / (rings - 1)
        rx = top_radii[0] + f * (bottom_radii[0] - top_radii[0])
        rz = top_radii[1] + f * (bottom_radii[1] - top_radii[1])
        th = 2 * np.pi * (np.arange(segments) + 0.5 * (i % 2)) / segments
        rows.append(np.stack([rx * np.sin(th), np.full(segments, y), z + rz * np.cos(th)], 1))
    v = np.concatenate(rows)
    faces = []
    for i in range(rings - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            faces += [[a, b, c], [b, d, c]] if i % 2 == 0 else [[a, d, c], [a, b, d]]
    f = np.array(faces, dtype=np.int32)
    distance, mirror = cKDTree(v).query(v * [-1.0, 1.0, 1.0])  # the tube is its own mirror image
    assert distance.max() < 1e-9
    return Garment(
        name="tube", template="tube", category=category, vertices=v, faces=f,
        uv=np.random.default_rng(0).random((len(v), 2)).astype(np.float32), uv_faces=f.copy(), panels=["tube"],
        panel_of_face=np.zeros(len(f), np.int32),
        boundaries={"waist": [np.arange(segments)], "hem": [np.arange((rings - 1) * segments, rings * segments)]},
        mirror=mirror.astype(np.int32), skin_joints=np.zeros((len(v), 1), np.int32),
        skin_weights=np.ones((len(v), 1), np.float32))


def skirt(body) -> Garment:
    """A straight skirt around this body: 2 cm above the waist down to 5 cm above the knee."""
    m = body.measurements
    r = m["hip_circumference"] / (2 * np.pi)
    return tube(m["waist_height"] + 0.02, m["knee_height"] + 0.05, (r * 1.15, r * 0.95), (r * 1.35, r * 1.15))


# --- targets -------------------------------------------------------------------------------------

def test_length_words_follow_the_landmarks(body):
    knee = 0.5 * (body.landmarks["knee_left"][1] + body.landmarks["knee_right"][1]) - body.vertices[:, 1].min()
    ankle = 0.5 * (body.landmarks["ankle_left"][1] + body.landmarks["ankle_right"][1]) - body.vertices[:, 1].min()
    current = {"hem_height": 0.6}
    (t,) = resolve_targets({"length": "knee"}, body, current)
    assert t.kind == "hem_height" and t.value == pytest.approx(knee, abs=1e-9)
    (t,) = resolve_targets({"length": "midi"}, body, current)
    assert t.value == pytest.approx(knee - 0.4 * (knee - ankle), abs=1e-9)
    (t,) = resolve_targets({"length_delta_cm": 5.0}, body, current)
    assert t.value == pytest.approx(0.55)  # five centimetres longer hangs five centimetres lower
    (t,) = resolve_targets({"hem_above_floor_cm": 60.0}, body, current)
    assert t.value == pytest.approx(0.60)


def test_sleeve_words_are_arc_lengths_down_the_arm(body):
    lm = body.landmarks
    upper = np.mean([np.linalg.norm(lm[f"elbow_{s}"] - lm[f"shoulder_{s}"]) for s in ("left", "right")])
    fore = np.mean([np.linalg.norm(lm[f"wrist_{s}"] - lm[f"elbow_{s}"]) for s in ("left", "right")])
    current = {"sleeve_end": 0.2}
    assert resolve_targets({"sleeve": "elbow"}, body, current)[0].value == pytest.approx(upper)
    assert resolve_targets({"sleeve": "three-quarter"}, body, current)[0].value == pytest.approx(upper + 0.55 * fore)
    assert resolve_targets({"sleeve": "sleeveless"}, body, current) == []  # topology stays: no target
    assert resolve_targets({"sleeve": "long"}, body, {}) == []  # a garment without cuffs gets none


def test_arc_position_projects_onto_the_nearer_bone():
    arm = torch.tensor([[0.0, 0, 0], [0, -0.3, 0], [0.3, -0.3, 0]], dtype=torch.float64)
    assert _arc_position(torch.tensor([0.02, -0.1, 0.0], dtype=torch.float64), arm).item() == pytest.approx(0.1)
    assert _arc_position(torch.tensor([0.2, -0.28, 0.0], dtype=torch.float64), arm).item() == pytest.approx(0.5)


# --- blocking cylinders ---------------------------------------------------------------------------

def test_cylinders_per_category(body):
    names = lambda c: blocking_cylinders(body, c)[3]
    assert names("upper") == ["wrist_left", "wrist_right", "neck"]
    assert names("lower") == ["ankle_left", "ankle_right", "waist"]
    assert names("full") == ["wrist_left", "wrist_right", "neck", "ankle_left", "ankle_right"]


def test_cylinders_hold_the_hand_and_not_the_forearm(body):
    ends, dirs, radii, _ = blocking_cylinders(body, "upper")
    lm = body.landmarks
    axis = (lm["wrist_left"] - lm["elbow_left"]) / np.linalg.norm(lm["wrist_left"] - lm["elbow_left"])
    hand = lm["wrist_left"] + 0.06 * axis
    forearm = 0.5 * (lm["wrist_left"] + lm["elbow_left"])
    head = lm["crown"] - np.array([0.0, 0.08, 0.0])
    inside = inside_cylinders(np.stack([hand, forearm, head, lm["bust"]]), ends, dirs, radii)
    assert inside.tolist() == [True, False, True, False]


def test_inside_cylinders_against_brute_force():
    rng = np.random.default_rng(3)
    ends, dirs, radii = rng.normal(size=(2, 3)), rng.normal(size=(2, 3)), np.array([0.5, 0.8])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    points = rng.normal(size=(500, 3))
    expected = np.zeros(500, bool)
    for i, p in enumerate(points):
        for e, d, r in zip(ends, dirs, radii):
            t = float(np.dot(p - e, d))
            foot = e + t * d
            expected[i] |= t > 0 and np.linalg.norm(p - foot) < r
    assert (inside_cylinders(points, ends, dirs, radii) == expected).all()


# --- measurements ---------------------------------------------------------------------------------

def test_tube_measurements_are_its_geometry(body, body_bvh):
    g = tube(1.0, 0.6, (0.2, 0.15), (0.2, 0.15))
    m = GarmentMeasures(g, body, body_bvh)
    got = m.measure(torch.as_tensor(g.vertices))
    assert got["hem_height"].item() == pytest.approx(0.6 - body.vertices[:, 1].min(), abs=1e-12)
    assert got["flare"].item() == pytest.approx(1.0)
    wider = g.vertices * np.array([1.5, 1.0, 1.0]) + np.array([0.0, 0.0, 0.014 * (1 - 1.0)])
    perimeter = lambda p: np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1).sum()
    hem = g.boundaries["hem"][0]
    assert m.measure(torch.as_tensor(wider))["flare"].item() == pytest.approx(perimeter(wider[hem]) / perimeter(g.vertices[hem]))


def test_ease_is_libigls_mean_signed_distance_of_the_band_samples(body, body_bvh):
    """The ease, computed on the device with a sample mask (no read-back), against libigl's signed
    distance of the same samples, selected on the host; a tube below the band has none."""
    import igl

    from tailor_warp.fit.measure import EASE_SAMPLES
    from tailor_warp.fit.targets import Target, ease_band
    from tailor_warp.kernels import sample_surface

    g = skirt(body)
    m = GarmentMeasures(g, body, body_bvh)
    v = torch.as_tensor(g.vertices)
    ease, count = m.ease(v, seed=4)
    points = sample_surface(v, torch.as_tensor(g.faces), EASE_SAMPLES, seed=4)[0].numpy()
    low, high, half_width = ease_band(body, "lower")
    band = points[(points[:, 1] > low) & (points[:, 1] < high) & (np.abs(points[:, 0]) < half_width)]
    distance = igl.signed_distance(band, body.vertices, body.faces, sign_type=igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL)[0]
    assert int(count) == len(band) > 100
    assert float(ease) == pytest.approx(distance.mean(), abs=2e-6)  # float32 closest points
    knee = body.measurements["knee_height"] + float(body.vertices[:, 1].min())
    short = tube(knee + 0.1, knee, (0.1, 0.1), (0.1, 0.1))
    below = GarmentMeasures(short, body, body_bvh)
    assert "ease" not in below.measure(torch.as_tensor(short.vertices))
    error = below.errors(torch.as_tensor(short.vertices), [Target("ease", 0.02, "test")])["ease"]
    assert float(error) == 0.0  # no samples in the band: no pull, and no host read to find out


def test_measure_loss_gradient_matches_finite_differences(body, body_bvh):
    g = skirt(body)
    m = GarmentMeasures(g, body, body_bvh)
    targets = resolve_targets({"length": "knee", "flare": "a-line"}, body, {"hem_height": 0.5, "flare": 1.0})
    center, scale = normalization(g.vertices)
    guide = MeasureGuidance(m, targets, center, scale)
    v = torch.as_tensor((g.vertices - center) / scale).requires_grad_(True)
    faces = torch.as_tensor(g.faces)
    guide.loss(v, faces, 0, 1).backward()
    for i in (int(g.boundaries["hem"][0][3]), int(g.boundaries["hem"][0][17])):
        for c in range(3):
            plus, minus = v.detach().clone(), v.detach().clone()
            plus[i, c] += 1e-6
            minus[i, c] -= 1e-6
            fd = (guide.loss(plus, faces, 0, 1) - guide.loss(minus, faces, 0, 1)).item() / 2e-6
            assert v.grad[i, c].item() == pytest.approx(fd, rel=1e-4, abs=1e-8)


# --- report figures -------------------------------------------------------------------------------

def test_triangle_quality_figures():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0, 1, 0]])
    assert min_corner_deg(v, np.array([[0, 1, 2]])) == pytest.approx(60.0)
    assert min_corner_deg(v, np.array([[0, 1, 3]])) == pytest.approx(45.0)
    # two faces sharing edge 0-1 of a flat strip; pushing vertex 2 across the edge folds face 0
    # over face 1 (both then count as folded); a template that came folded is not the fit's doing
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]])
    faces = np.array([[0, 1, 2], [1, 0, 3]])
    folded = v.copy()
    folded[2, 1] = -0.5
    assert folded_faces(v, faces).tolist() == [False, False]
    assert folded_faces(folded, faces).tolist() == [True, True]
    assert flipped_faces(v, folded, faces) == 2 and flipped_faces(folded, v, faces) == 0
    assert edge_face_pairs(faces).tolist() == [[0, 1]]
    # three faces on one edge (a non-manifold seam): every pair of them meets there
    fan = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert sorted(map(sorted, edge_face_pairs(fan).tolist())) == [[0, 1], [0, 2], [1, 2]]
    # on a manifold mesh the pairs are trimesh's face adjacency, each once; a fan of 4 on a seam adds its 6 pairs
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    pairs = {tuple(sorted(p)) for p in edge_face_pairs(sphere.faces).tolist()}
    assert len(pairs) == len(edge_face_pairs(sphere.faces)) == len(sphere.face_adjacency)
    assert pairs == {tuple(sorted(p)) for p in sphere.face_adjacency.tolist()}
    seam = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 0, 5], [2, 1, 6]])
    assert sorted(map(sorted, edge_face_pairs(seam).tolist())) == [[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [1, 3], [2, 3]]


def test_mirror_error_is_zero_for_mirrored_points_and_the_offset_otherwise():
    p = np.random.default_rng(0).normal(size=(200, 3))
    sym = np.concatenate([p, p * [-1, 1, 1]])
    assert mirror_error_mm(sym) == pytest.approx(0.0)
    assert mirror_error_mm(np.array([[0.001, 0.0, 0.0]])) == pytest.approx(2.0)  # its mirror is 2 mm away


# --- fits -----------------------------------------------------------------------------------------

FAST = FitSettings(iterations=100, samples=4000)


@pytest.fixture(scope="module")
def knee_fit(body):
    g = skirt(body)
    g.design = {"flare": 1.25}  # cut a little flared: "a-line" (1.5) asks the fit for 1.2 times its hem
    spec = GarmentSpec(category="lower", template="tube", fit={"length": "knee", "flare": "a-line"})
    return g, *fit_garment(g, body, spec, settings=FAST)


def test_a_diverged_fit_is_a_failed_check_not_bad_input(body):
    from tailor_warp.errors import CheckFailedError

    class NaNGuidance:
        def loss(self, vertices, faces, iteration, iterations):
            return vertices.sum() * float("nan")

    spec = GarmentSpec(category="lower", template="tube")
    with pytest.raises(CheckFailedError, match="diverged by iteration 0") as failed:
        fit_garment(skirt(body), body, spec, guidance=NaNGuidance(), settings=FAST)
    assert failed.value.exit_code == 3


def test_fit_meets_targets_without_penetration(knee_fit):
    _, _, report = knee_fit
    assert report.penetration_share <= 0.001
    assert {t.kind for t in report.targets} == {"hem_height", "flare"}
    for t in report.targets:
        assert t.error_cm < 1.5, t
    assert report.min_angle_after_deg >= 15.0 and report.flipped_faces == 0


def test_fit_keeps_topology_and_uvs_exactly(knee_fit):
    before, after, report = knee_fit
    assert after.faces is before.faces or np.array_equal(after.faces, before.faces)
    assert np.array_equal(after.uv, before.uv) and np.array_equal(after.uv_faces, before.uv_faces)
    assert after.boundaries is before.boundaries and after.vertices.shape == before.vertices.shape
    assert not np.allclose(after.vertices, before.vertices)
    assert report.iterations == FAST.iterations and report.to_dict()["targets"][0]["kind"] in ("hem_height", "flare")


def test_fit_pushes_a_penetrating_garment_out(body):
    m = body.measurements
    r = m["hip_circumference"] / (2 * np.pi)
    tight = tube(m["waist_height"] - 0.02, m["hip_height"] - 0.08, (r * 0.9, r * 0.75), (r * 0.95, r * 0.8))
    spec = GarmentSpec(category="lower", template="tube")
    _, report = fit_garment(tight, body, spec, settings=FitSettings(iterations=100, samples=3000))
    assert report.penetration_share_before > 0.05
    assert report.penetration_share <= 0.001


def test_cpu_fit_runs_torch_on_one_thread_and_restores_the_setting(body):
    class ThreadCount:  # a guidance that only records torch's thread count during the iterations
        def __init__(self) -> None:
            self.seen: set[int] = set()

        def loss(self, vertices, faces, iteration, iterations):
            self.seen.add(torch.get_num_threads())
            return vertices.sum() * 0.0

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        guide = ThreadCount()
        fit_garment(skirt(body), body, GarmentSpec(category="lower", template="tube"), guidance=guide,
                    settings=FitSettings(iterations=3, samples=500, device="cpu"))
        assert guide.seen == {1}
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_graph_fit_replays_the_eager_iterations(body):
    """The fit replayed from one CUDA graph ends where the same iterations launched one by one end
    (atomic float sums on the GPU differ in the last bit, so within 0.05 mm, not bitwise)."""
    spec = GarmentSpec(category="lower", template="tube", fit={"length": "knee", "ease": "loose"})
    fits = {graph: fit_garment(skirt(body), body, spec, settings=FitSettings(iterations=30, device="cuda:0", cuda_graph=graph))
            for graph in (True, False)}
    assert fits[True][1].cuda_graph and not fits[False][1].cuda_graph
    moved = np.abs(fits[False][0].vertices - skirt(body).vertices).max()
    assert moved > 1e-3  # 30 iterations did change the garment
    assert np.abs(fits[True][0].vertices - fits[False][0].vertices).max() < 5e-5
    for name, loss in fits[False][1].final_losses.items():
        assert fits[True][1].final_losses[name] == pytest.approx(loss, rel=1e-3, abs=1e-6), name


def _two_skirts(body):
    """The knee skirt, and the same skirt tessellated more coarsely: ``(garment, spec, guidance)`` items."""
    m = body.measurements
    r = m["hip_circumference"] / (2 * np.pi)
    coarse = tube(m["waist_height"] + 0.02, m["knee_height"] + 0.05, (r * 1.15, r * 0.95), (r * 1.35, r * 1.15), segments=48, rings=24)
    spec = GarmentSpec(category="lower", template="tube", fit={"length": "knee", "ease": "loose"})
    return [(skirt(body), spec, "measure"), (coarse, spec, "measure")]


def test_garments_fitted_together_on_the_cpu_are_each_fitted_as_alone(body):
    items = _two_skirts(body)
    settings = FitSettings(iterations=4, samples=500, device="cpu")
    together = fit_garments(items, body, settings)
    assert [len(g.vertices) for g, _ in together] == [len(g.vertices) for g, _, _ in items]
    for (garment, spec, guidance), (fitted, report) in zip(items, together):
        alone, alone_report = fit_garment(garment, body, spec, guidance, settings=settings)
        np.testing.assert_array_equal(fitted.vertices, alone.vertices)
        assert report.final_losses == alone_report.final_losses


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_garments_fitted_together_in_one_cuda_graph_end_where_each_alone_ends(body):
    """Two garments iterated side by side, a stream each, in one captured CUDA graph, end where
    each garment's own fit ends (within the atomic float sums' last bits, as the graph test).
    Without the free translation: where a garment's gradient along it is only float noise, Adam
    turns the noise into full steps, and the runs part by millimetres whichever way they run."""
    items = _two_skirts(body)
    settings = FitSettings(iterations=12, device="cuda:0", free_translation=False)  # 8 replays: the noise has not grown yet
    together = fit_garments(items, body, settings)
    for (garment, spec, guidance), (fitted, report) in zip(items, together):
        alone, alone_report = fit_garment(garment, body, spec, guidance, settings=settings)
        assert report.cuda_graph and alone_report.cuda_graph
        assert np.abs(alone.vertices - garment.vertices).max() > 5e-4  # the iterations did change the garment
        assert np.abs(fitted.vertices - alone.vertices).max() < 5e-5
        for name, loss in alone_report.final_losses.items():
            assert report.final_losses[name] == pytest.approx(loss, rel=1e-3, abs=1e-6), name


class _Uncapturable:
    """A guidance with no ``capturable`` attribute: its fit must launch every iteration eagerly."""

    def loss(self, vertices, faces, iteration, iterations):
        return (vertices[:, 1] ** 2).mean() * 0.0


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_a_garment_that_cannot_be_captured_iterates_alone_beside_the_outfits_cuda_graph(body):
    (first, spec, guide), (second, second_spec, _) = _two_skirts(body)
    settings = FitSettings(iterations=12, device="cuda:0", free_translation=False)
    together = fit_garments([(first, spec, guide), (second, second_spec, _Uncapturable())], body, settings)
    assert [report.cuda_graph for _, report in together] == [True, False]
    alone, _ = fit_garment(second, body, second_spec, _Uncapturable(), settings=settings)
    assert np.abs(together[1][0].vertices - alone.vertices).max() < 5e-5


def test_samples_default_to_the_papers_on_cuda_and_fewer_on_the_cpu():
    assert FitSettings().samples_on("cuda:0") == 50_000  # Tailor, section 4.1
    assert FitSettings().samples_on("cpu") == 5_000
    assert FitSettings(samples=1234).samples_on("cpu") == FitSettings(samples=1234).samples_on("cuda") == 1234


def test_bad_inputs_raise(body):
    g = skirt(body)
    spec = GarmentSpec(category="lower", template="tube")
    with pytest.raises(InvalidParameterError, match="expected 'measure'"):
        fit_garment(g, body, spec, guidance="clip", settings=FitSettings(iterations=1, samples=10))
    with pytest.raises(InvalidParameterError, match="negative"):
        fit_garment(g, body, spec, settings=FitSettings(iterations=-1))
    with pytest.raises(InvalidParameterError, match="not positive"):
        fit_garment(g, body, spec, settings=FitSettings(iterations=1, samples=0))
    g.vertices = g.vertices.copy()
    g.vertices[0, 0] = np.nan
    with pytest.raises(InvalidMeshError, match="NaN"):
        fit_garment(g, body, spec, settings=FitSettings(iterations=1, samples=10))
