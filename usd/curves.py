"""Strands written with as few Catmull-Rom control points as keep their curve within a tolerance.

A groom grows every strand with one fixed count of points (16 a strand for the preview density,
more for curls and guides), spaced evenly along the strand. Where a strand bends slowly (toward
the tips, most of a guide) fewer control points draw the same curve, so ``hair.usdc`` stores each
strand with its own count (``curveVertexCounts`` varies): the root and the tip always, and between
them the points without which the pinned, uniform Catmull-Rom curve would leave ``tolerance`` of
the curve through all the points (USD's ``pinned`` wrap: phantom points ``P[-1] = 2 P[0] - P[1]``
and ``P[n] = 2 P[n-1] - P[n-2]``, the rule in UsdGeom's schema).

The tolerance (``SCALP_TOLERANCE_M``, 0.5 mm) is about six strand widths (80 um at the root) and
well under what a groom varies by on its own: children are frizzed and clumped by millimetres and
wound into helices of 2.5 mm radius or more. It is also under the clearance the growth keeps from
the skin and the garments (``groom.CHILD_CLEARANCE_M``, 1.2 mm), so a simplified scalp strand
stays at least 0.7 mm out wherever the full one was pushed out. Face grooms keep only 0.4 mm
(``groom.FACE_CLEARANCE_M``), so eyebrows and facial hair use half of it (``FACE_TOLERANCE_M``).
The guides are simplified to the scalp tolerance too: a child blended from them moves by at most
that much.

How the distance is measured: both curves are sampled at four places a segment of the full strand,
and each sample is held to 90 % of the tolerance (the peak may fall between two samples) in both
directions: from the full curve to the simplified one and back. A sample's distance is taken to a
point of the other curve found by one Gauss-Newton step from the corresponding parameter (the same
place of the segment between the kept points around it), or to that parameter's point if nearer:
always a point of the curve, so never less than the true closest distance. The corresponding
point alone would not do: dropping a point stretches the parameter over a longer segment, which
slides it along the curve by millimetres without the curve moving.

Which points are dropped: each interior point is tried once, straightest bend first, and stays
out when the curves still agree; the trials of a strand run in order in one Warp thread
(``tailor_warp.kernels.curves``), the strands in parallel. Dropping a point changes the
cubics from the second kept point before it to the second after; only those segments are
compared (``WINDOW_SEGMENTS`` of them; the whole strand where the changed ones reach further).
Points whose turn angle times their segments' length exceeds ``SCREEN`` tolerances are not tried:
keeping a point is always safe.

Widths are not re-fitted: the taper is linear in the point index, which is linear in arc length
(the points are evenly spaced), so each kept point keeps its own width from the full strand's
taper. They stay the handful of distinct values the crate file stores as a small table.
"""

from __future__ import annotations

import numpy as np

SCALP_TOLERANCE_M = 0.5e-3
FACE_TOLERANCE_M = 0.2e-3
SAMPLES_PER_SEGMENT = 4
SAMPLING_MARGIN = 0.9  # samples are held to this share of the tolerance: the peak can fall between two
SCREEN = 6.0  # points are tried where turn angle x segment length is at most this many tolerances
WINDOW_SEGMENTS = 8  # a point is dropped only where the segments it changes span at most this many


def tolerance_for(region: str) -> float:
    """The simplification tolerance of a groom of ``region`` (``scalp``, ``brow`` or ``face``)."""
    return SCALP_TOLERANCE_M if region == "scalp" else FACE_TOLERANCE_M


def catmull_rom(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Pinned uniform Catmull-Rom curves through ``points`` (S, P, 3) at parameters in [0, P - 1]:
    ``s`` (N,) for every curve alike, or (S, N) one row a curve; returns (S, N, 3)."""
    p = np.asarray(points, dtype=np.float64)
    ext = np.concatenate([2.0 * p[:, :1] - p[:, 1:2], p, 2.0 * p[:, -1:] - p[:, -2:-1]], axis=1)
    s = np.broadcast_to(np.asarray(s, dtype=np.float64), (len(p), np.shape(s)[-1]))
    seg = np.minimum(np.floor(s).astype(np.int64), p.shape[1] - 2)
    rows = np.arange(len(p))[:, None]
    return _blend(ext[rows, seg], ext[rows, seg + 1], ext[rows, seg + 2], ext[rows, seg + 3], (s - seg)[..., None])


def _blend(p0, p1, p2, p3, t):
    t2, t3 = t * t, t * t * t
    return 0.5 * (2.0 * p1 + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 + (3.0 * (p1 - p2) + p3 - p0) * t3)


def kept_points(points: np.ndarray, tolerance: float, device: str | None = None) -> np.ndarray:
    """(S, P) bool: the control points each strand of ``points`` (S, P, 3) keeps within ``tolerance`` metres.

    Interior points are tried one at a time, each strand in its own order (the straightest bend
    first), and a point stays out when the curve without it is still within ``tolerance`` of the
    full one. The trials run in Warp (``tailor_warp.kernels.curves``, one thread a strand) on
    ``device`` (CUDA where there is one).
    """
    import warp as wp

    from tailor_warp.devices import resolve_device
    from tailor_warp.kernels.curves import greedy_kept_kernel

    p = np.asarray(points, dtype=np.float64)
    strands, count = p.shape[:2]
    if count <= 2 or strands == 0:
        return np.ones((strands, count), dtype=bool)
    edge = np.diff(p, axis=1)
    length = np.linalg.norm(edge, axis=2)
    edge /= np.maximum(length, 1e-12)[..., None]
    turn = np.arccos(np.clip(np.einsum("spd,spd->sp", edge[:, 1:], edge[:, :-1]), -1.0, 1.0))  # at each interior point
    order = np.argsort(turn, axis=1, kind="stable")
    # a point whose turn sweeps more than this beside it is never worth trying (keeping it is always safe)
    worth = np.take_along_axis(turn * 0.5 * (length[:, 1:] + length[:, :-1]) <= SCREEN * tolerance, order, axis=1)
    device = resolve_device(device)
    kept = wp.ones((strands, count), dtype=wp.int32, device=device)
    wp.launch(greedy_kept_kernel, strands, device=device,
              inputs=[wp.array(p, dtype=wp.vec3d, device=device), wp.array((order + 1).astype(np.int32), device=device),
                      wp.array(worth.astype(np.int32), device=device), count, min(count - 1, WINDOW_SEGMENTS),
                      SAMPLES_PER_SEGMENT, SAMPLING_MARGIN * tolerance, kept])
    return kept.numpy().astype(bool)


def simplified(points: np.ndarray, widths: np.ndarray, tolerance: float,
               device: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(curve vertex counts (S,), points (sum, 3), widths (sum,)): ``points`` (S, P, 3) with only
    the control points :func:`kept_points` keeps (on ``device``), each with its own width from ``widths`` (P,)."""
    kept = kept_points(points, tolerance, device)
    return (kept.sum(axis=1).astype(np.int32), np.asarray(points)[kept],
            np.broadcast_to(np.asarray(widths), kept.shape)[kept])


def resampled(points: np.ndarray, counts: np.ndarray, count: int) -> np.ndarray:
    """(S, ``count``, 3): each stored curve (``points`` flat, ``counts`` per curve) evaluated at
    ``count`` points evenly spaced along its arc length, root and tip included (how the grower
    spaces a strand's points), so a simplified groom reads back in the shape it was grown in."""
    counts = np.asarray(counts, dtype=np.int64)
    points = np.asarray(points, dtype=np.float64)
    out = np.empty((len(counts), count, 3))
    starts = np.cumsum(counts) - counts
    for c in np.unique(counts):
        mine = np.flatnonzero(counts == c)
        strands = points[starts[mine, None] + np.arange(c)]
        if c == count:
            out[mine] = strands
            continue
        s = np.linspace(0.0, c - 1, (max(count, c) - 1) * SAMPLES_PER_SEGMENT + 1)  # chords short of the arc by under 0.1 %
        dense = catmull_rom(strands, s)
        arc = np.concatenate([np.zeros((len(mine), 1)), np.cumsum(np.linalg.norm(np.diff(dense, axis=1), axis=2), axis=1)], axis=1)
        # arc-length fractions, row r shifted by 2 r, so one sorted search serves every row
        rows = 2.0 * np.arange(len(mine))[:, None]
        f = arc / np.maximum(arc[:, -1:], 1e-12) + rows
        q = (np.linspace(0.0, 1.0, count)[None, :] + rows).ravel()
        hi = np.clip(np.searchsorted(f.ravel(), q), 1, f.size - 1)
        lo = hi - 1
        w = np.clip((q - f.ravel()[lo]) / np.maximum(f.ravel()[hi] - f.ravel()[lo], 1e-15), 0.0, 1.0)
        at = (s[lo % len(s)] + w * (s[hi % len(s)] - s[lo % len(s)])).reshape(len(mine), count)
        out[mine] = catmull_rom(strands, at)
        out[mine, 0], out[mine, -1] = strands[:, 0], strands[:, -1]
    return out
