"""Strand simplification (tailor_warp.usd.curves), measured by its own Catmull-Rom evaluation.

The curves are evaluated here from UsdGeom's definition (the catmullRom basis matrix, pinned
phantom points P[-1] = 2 P[0] - P[1] and P[n] = 2 P[n-1] - P[n-2]), densely, and compared by
scipy's cKDTree closest points in both directions.
"""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp
from scipy.spatial import cKDTree

from tailor_warp.usd.curves import SCALP_TOLERANCE_M, kept_points, resampled, simplified

# UsdGeom's catmullRom basis (vstep 1), rows for t^3, t^2, t, 1
CATMULL_ROM = 0.5 * np.array([[-1.0, 3.0, -3.0, 1.0], [2.0, -5.0, 4.0, -1.0], [-1.0, 0.0, 1.0, 0.0], [0.0, 2.0, 0.0, 0.0]])
SPACING_M = 2e-5  # dense samples 20 um apart: a closest-sample distance overstates by at most half of that


def dense_curve(points: np.ndarray) -> np.ndarray:
    """A pinned catmull-Rom curve through ``points`` (P, 3), sampled about every SPACING_M."""
    p = np.concatenate([2 * points[:1] - points[1:2], points, 2 * points[-1:] - points[-2:-1]])
    pieces = []
    for i in range(len(points) - 1):
        chord = np.linalg.norm(points[i + 1] - points[i])
        t = np.linspace(0.0, 1.0, max(8, int(2 * chord / SPACING_M)), endpoint=(i == len(points) - 2))
        powers = np.stack([t**3, t**2, t, np.ones_like(t)], axis=1)
        pieces.append(powers @ CATMULL_ROM @ p[i : i + 4])
    return np.concatenate(pieces)


def hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    return max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max())


def drooping_strands(count: int, points: int, rng: np.random.Generator) -> np.ndarray:
    """Strands like a long straight groom's: 0.5 m in evenly spaced points, out from a head-sized
    sphere, bending down under gravity at their own rates, with a slow wave and a drift."""
    out = np.empty((count, points, 3))
    u = np.linspace(0.0, 1.0, points)
    for k in range(count):
        root = rng.normal(size=3)
        root = 0.1 * root / np.linalg.norm(root)
        heading = np.array([root[0], abs(root[1]), root[2]]) / 0.1
        angle = rng.uniform(1.2, 2.0) * u**rng.uniform(0.3, 0.6)  # radians turned toward -y along the strand
        down = np.array([0.0, -1.0, 0.0])
        direction = np.cos(angle)[:, None] * heading + np.sin(angle)[:, None] * down
        direction[:, 0] += 0.06 * np.sin(2 * np.pi * u * rng.uniform(1.0, 3.0) + rng.uniform(0, 2 * np.pi)) + 0.02 * u * rng.normal()
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        steps = direction[:-1] * (0.5 / (points - 1))  # evenly spaced, as the grower spaces them
        out[k] = root + np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    return out


DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("points", [16, 45])
def test_simplified_curve_stays_within_the_tolerance(points, device):
    rng = np.random.default_rng(5)
    strands = drooping_strands(30, points, rng)
    widths = np.linspace(80e-6, 24e-6, points)
    counts, flat, kept_widths = simplified(strands, widths, SCALP_TOLERANCE_M, device=device)
    assert counts.sum() < 0.97 * strands.shape[0] * points  # it does drop points of these
    assert (counts >= 2).all() and counts.sum() == len(flat) == len(kept_widths)
    starts = np.cumsum(counts) - counts
    worst = 0.0
    for k, strand in enumerate(strands):
        mine = flat[starts[k] : starts[k] + counts[k]]
        np.testing.assert_array_equal(mine[0], strand[0])  # root kept exactly
        np.testing.assert_array_equal(mine[-1], strand[-1])  # tip kept exactly
        # each kept point is one of the strand's own, with its own width of the taper
        index = [int(np.flatnonzero((strand == q).all(axis=1))[0]) for q in mine]
        assert index == sorted(index)
        np.testing.assert_array_equal(kept_widths[starts[k] : starts[k] + counts[k]], widths[index])
        worst = max(worst, hausdorff(dense_curve(strand), dense_curve(mine)))
    assert worst <= SCALP_TOLERANCE_M + SPACING_M / 2
    assert worst > 0.2 * SCALP_TOLERANCE_M  # the tolerance is used, not far undershot


@pytest.mark.skipif(len(DEVICES) < 2, reason="needs CUDA")
def test_the_kernel_keeps_the_same_points_on_every_device():
    strands = drooping_strands(200, 16, np.random.default_rng(8))
    kept = [kept_points(strands, SCALP_TOLERANCE_M, device=d) for d in DEVICES]
    assert kept[0].sum() < 0.97 * kept[0].size
    np.testing.assert_array_equal(kept[0], kept[1])


def test_straight_strand_drops_most_of_its_points():
    # the removal is greedy (one point at a time, each kept out only while the curve still agrees),
    # so it need not reach the two points a line needs; it must come near
    strand = np.linspace([0.0, 1.6, 0.1], [0.0, 1.2, 0.3], 16)[None]
    kept = kept_points(strand, SCALP_TOLERANCE_M)[0]
    assert kept[0] and kept[-1] and kept.sum() <= 6
    assert hausdorff(dense_curve(strand[0]), dense_curve(strand[0, kept])) <= SPACING_M


def test_tight_curl_keeps_every_point():
    # a coily strand: 3 mm helix radius, one turn every 6 points along its axis
    s = np.arange(24)
    curl = np.stack([0.003 * np.cos(2 * np.pi * s / 6), -0.002 * s, 0.003 * np.sin(2 * np.pi * s / 6)], axis=1)[None]
    assert kept_points(curl, SCALP_TOLERANCE_M).all()


def test_resampled_strands_lie_on_the_stored_curve_evenly_spaced():
    rng = np.random.default_rng(2)
    strands = drooping_strands(20, 16, rng)
    counts, flat, _ = simplified(strands, np.ones(16), SCALP_TOLERANCE_M)
    back = resampled(flat, counts, 16)
    assert back.shape == strands.shape
    starts = np.cumsum(counts) - counts
    for k in range(len(strands)):
        stored = dense_curve(flat[starts[k] : starts[k] + counts[k]])
        assert cKDTree(stored).query(back[k])[0].max() <= SPACING_M
        np.testing.assert_array_equal(back[k, [0, -1]], strands[k, [0, -1]])
        steps = np.linalg.norm(np.diff(back[k], axis=0), axis=1)
        assert steps.max() - steps.min() < 0.05 * steps.mean()  # evenly spaced, as grown
