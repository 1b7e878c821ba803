"""``tailor bench njf``: the reference computes the Warp kernels' loss, and its own gradient is right.

Both sides are the bench's own objects (``WarpStep``, ``ReferenceStep``) on the bench's skirt and
capsule. On the same Jacobians and the same samples (Warp's draw, interpolated by each side) every
term's value and gradient with respect to the Jacobians agree within float32 round-off. The
reference is checked apart: its closest points and signs against libigl's ``signed_distance``,
and its gradient against central differences in float64. The first two run with the CPU reference's
searches (KD-tree, AABB tree) and the CUDA reference's (torch brute force, candidate prefilter) on
the CPU, which are the functions ``--device cuda`` runs on the GPU.
"""

from __future__ import annotations

import argparse

import igl
import numpy as np
import pytest
import torch

from tailor_warp import kernels as K
from tailor_warp.bench import njf
from tailor_warp.bench.njf_reference import ClosestPoints, ReferenceStep

SEARCHES = ["tree", "torch"]


def wide_cylinders():
    """One blocking cylinder around the skirt's lower half (the bench's leg cylinders start inside it)."""
    return K.cylinders([[0.0, 0.8, 0.0]], [[0.0, -1.0, 0.0]], [0.3])


SMALL_BODY = (30, 40)  # the bench's capsule at 1,202 vertices, to keep the brute-force searches quick


@pytest.fixture(scope="module")
def scene():
    bv, bf = njf.body(SMALL_BODY)
    gv, gf = njf.skirt(600)
    return gv, gf, bv, bf


def _perturbed(jac: torch.Tensor, seed: int, scale: float = 0.03) -> torch.Tensor:
    noise = torch.as_tensor(np.random.default_rng(seed).normal(scale=scale, size=jac.shape), dtype=jac.dtype)
    return (jac.detach() + noise).contiguous()


def _terms_and_gradients(side, jac: torch.Tensor, sample) -> dict[str, tuple[float, torch.Tensor]]:
    """Each term's value and its gradient w.r.t. ``jac``, the samples taken by ``sample(v)``."""
    jac = jac.clone().requires_grad_()
    v = side.vertices(jac)
    losses = side.losses(v, sample(v))
    out = {}
    for name, term in losses.items():
        value = term()
        (grad,) = torch.autograd.grad(value, jac, retain_graph=True)
        out[name] = (float(value.detach()), grad.double())
    return out


@pytest.mark.parametrize("search", SEARCHES)
def test_reference_and_warp_give_the_same_loss_and_gradient(scene, search):
    gv, gf, bv, bf = scene
    warp = njf.WarpStep(gv, gf, bv, bf, wide_cylinders(), "cpu", njf.EPS)
    ref = ReferenceStep(gv, gf, bv, bf, wide_cylinders(), "cpu", njf.EPS, search=search)
    jac = _perturbed(warp.initial_jacobians(), seed=1)
    drawn = {}

    def warp_samples(v):
        points, face_ids, barycentrics = K.sample_surface(v, warp.topology.faces, 4000, seed=7)
        drawn["samples"] = (face_ids.long(), barycentrics.detach())
        return points

    w = _terms_and_gradients(warp, jac, warp_samples)
    r = _terms_and_gradients(ref, jac, lambda v: ref.points_at(v, *drawn["samples"]))
    assert w["collision"][0] > 0 and w["blocking"][0] > 0  # the waist cuts into the body, the hem into the legs
    for name in njf.WEIGHTS:
        (wv, wg), (rv, rg) = w[name], r[name]
        assert rv == pytest.approx(wv, rel=2e-4, abs=1e-9), name
        assert float((wg - rg).norm()) <= 2e-3 * float(wg.norm()) + 1e-9, name


@pytest.mark.parametrize("search,candidates", [("tree", None), ("torch", 32), ("torch", 1)])
def test_reference_closest_points_match_libigl(scene, search, candidates):
    _, _, bv, bf = scene
    rng = np.random.default_rng(3)
    # points around the capsule's surface, inside and outside, and some near its axis
    base = bv[rng.integers(len(bv), size=1000)]
    points = np.concatenate([base + rng.normal(scale=0.03, size=base.shape), base[:40] * [0.2, 1.0, 0.2]])
    closest = ClosestPoints(bv, bf, search, torch.device("cpu"), torch.float64, **({"candidates": candidates} if candidates else {}))
    got = closest.signed_distance(torch.as_tensor(points)).numpy()
    expected, _, _, _ = igl.signed_distance(points, bv.astype(np.float64), bf.astype(np.int64), igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL)
    assert (expected < 0).sum() > 100 and (expected > 0).sum() > 100
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_reference_gradient_matches_finite_differences():
    # the searches only pick neighbours (checked above); the differentiated formulas are shared
    search = "tree"
    bv, bf = njf.body(SMALL_BODY)
    gv, gf = njf.skirt(120)
    ref = ReferenceStep(gv, gf, bv, bf, wide_cylinders(), "cpu", njf.EPS, search=search, dtype=torch.float64)
    jac0 = _perturbed(ref.initial_jacobians(), seed=2)
    rng = np.random.default_rng(4)
    face_ids = torch.as_tensor(rng.integers(len(gf), size=800))
    r = rng.random((800, 2))
    s = np.sqrt(r[:, :1])
    barycentrics = torch.as_tensor(np.concatenate([1 - s, s * (1 - r[:, 1:]), s * r[:, 1:]], axis=1))

    def loss(jac):
        v = ref.vertices(jac)
        terms = ref.losses(v, ref.points_at(v, face_ids, barycentrics))
        return sum(njf.WEIGHTS[name] * term() for name, term in terms.items())

    jac = jac0.clone().requires_grad_()
    (grad,) = torch.autograd.grad(loss(jac), jac)
    for k in range(3):
        direction = torch.as_tensor(np.random.default_rng(10 + k).normal(size=jac0.shape))
        h = 1e-6
        with torch.no_grad():
            numeric = (loss(jac0 + h * direction) - loss(jac0 - h * direction)) / (2 * h)
        analytic = (grad * direction).sum()
        assert float(analytic) == pytest.approx(float(numeric), rel=1e-5)


def test_bench_prints_per_part_rows_for_both_sides():
    args = argparse.Namespace(vertices="300", samples=2000, device="cpu", steps=1, warmup=1, terms=",".join(njf.WEIGHTS),
                              no_reference=False, solvers=False)
    rows = njf.measure(args)
    assert [row["side"] for row in rows] == ["warp", "reference", "ratio"]
    assert rows[1]["search"] == "tree"
    for row in rows[:2]:
        parts = [row[f"{part}_ms"] for part in njf.PARTS]
        assert all(ms > 0 for ms in parts)
        assert row["total_ms"] == pytest.approx(sum(parts), rel=1e-3, abs=0.01)
