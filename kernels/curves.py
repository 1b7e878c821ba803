"""Strand simplification as one Warp kernel (CPU and CUDA): the greedy pass of
``tailor_warp.usd.curves.kept_points``, one thread per strand.

A strand's trials run in order, each on the points the earlier ones kept, so a strand is one
thread's loop; strands are independent. Curves are the pinned uniform Catmull-Rom curves through
a strand's kept points, parametrised by the full strand's point index ``s`` (a segment between
kept points ``a`` and ``b`` spans ``s`` in [a, b]); both curves are evaluated where the window
samples them, in float64.
"""

from __future__ import annotations

import warp as wp


@wp.struct
class Cubic:
    """One segment's cubic in ``s``: start ``a``, span, and the coefficients of t = (s - a) / span."""

    a: wp.float64
    span: wp.float64
    c0: wp.vec3d
    c1: wp.vec3d
    c2: wp.vec3d
    c3: wp.vec3d


@wp.func
def _kept(kept: wp.array2d(dtype=wp.int32), strand: int, i: int, full: int) -> bool:
    return full != 0 or kept[strand, i] != 0


@wp.func
def segment_cubic(p: wp.array2d(dtype=wp.vec3d), kept: wp.array2d(dtype=wp.int32), strand: int, count: int, seg: int,
                  full: int) -> Cubic:
    """The cubic of the curve through the kept points (every point where ``full``) over full segment ``seg``."""
    a = seg
    while not _kept(kept, strand, a, full):
        a -= 1  # the root is always kept
    b = seg + 1
    while not _kept(kept, strand, b, full):
        b += 1  # and the tip
    pa, pb = p[strand, a], p[strand, b]
    two = wp.float64(2.0)
    p0 = two * pa - pb  # USD's pinned phantom points
    if a > 0:
        k = a - 1
        while not _kept(kept, strand, k, full):
            k -= 1
        p0 = p[strand, k]
    p3 = two * pb - pa
    if b < count - 1:
        k = b + 1
        while not _kept(kept, strand, k, full):
            k += 1
        p3 = p[strand, k]
    half = wp.float64(0.5)
    c = Cubic()
    c.a = wp.float64(a)
    c.span = wp.float64(b - a)
    c.c0 = pa
    c.c1 = half * (pb - p0)
    c.c2 = half * (two * p0 - wp.float64(5.0) * pa + wp.float64(4.0) * pb - p3)
    c.c3 = half * (wp.float64(3.0) * (pa - pb) + p3 - p0)
    return c


@wp.func
def cubic_point(c: Cubic, s: wp.float64) -> wp.vec3d:
    t = (s - c.a) / c.span
    return c.c0 + t * (c.c1 + t * (c.c2 + t * c.c3))


@wp.func
def cubic_tangent(c: Cubic, s: wp.float64) -> wp.vec3d:
    """d/ds of the curve."""
    t = (s - c.a) / c.span
    return (c.c1 + t * (wp.float64(2.0) * c.c2 + wp.float64(3.0) * t * c.c3)) / c.span


@wp.func
def closer_distance(p: wp.array2d(dtype=wp.vec3d), kept: wp.array2d(dtype=wp.int32), strand: int, count: int, full: int,
                    here: Cubic, seg: int, x: wp.vec3d, s: wp.float64, point: wp.vec3d, along: wp.vec3d, lo: int, hi: int) -> wp.float64:
    """The distance from ``x`` to the curve (``here`` is its cubic over ``seg``, ``point`` and ``along``
    its point and tangent at ``s``): the lesser of the distance to ``point`` and to the point one
    Gauss-Newton step toward the closest one, that step held to one segment and to [lo, hi]. Both
    are points of the curve, so never less than the true closest distance."""
    offset = x - point
    step = wp.dot(offset, along) / wp.max(wp.dot(along, along), wp.float64(1e-18))
    step = wp.clamp(step, wp.float64(-1.0), wp.float64(1.0))
    moved_s = wp.clamp(s + step, wp.float64(lo), wp.float64(hi))
    moved_seg = wp.clamp(int(wp.floor(moved_s)), lo, hi - 1)
    c = here
    if moved_seg != seg:
        c = segment_cubic(p, kept, strand, count, moved_seg, full)
    return wp.min(wp.length(offset), wp.length(x - cubic_point(c, moved_s)))


@wp.func
def window_agrees(p: wp.array2d(dtype=wp.vec3d), kept: wp.array2d(dtype=wp.int32), strand: int, count: int, first: int,
                  width: int, samples: int, limit: wp.float64) -> bool:
    """Whether the curve through the kept points stays within ``limit`` of the full one, both ways,
    at ``samples`` mid-samples of each of the ``width`` full segments from ``first``."""
    for seg in range(first, first + width):
        trial = segment_cubic(p, kept, strand, count, seg, 0)
        whole = segment_cubic(p, kept, strand, count, seg, 1)
        for q in range(samples):
            s = wp.float64(seg) + (wp.float64(q) + wp.float64(0.5)) / wp.float64(samples)  # never on a point
            on_kept, along_kept = cubic_point(trial, s), cubic_tangent(trial, s)
            on_full, along_full = cubic_point(whole, s), cubic_tangent(whole, s)
            to_kept = closer_distance(p, kept, strand, count, 0, trial, seg, on_full, s, on_kept, along_kept, first, first + width)
            to_full = closer_distance(p, kept, strand, count, 1, whole, seg, on_kept, s, on_full, along_full, 0, count - 1)
            if not (wp.max(to_kept, to_full) <= limit):  # NaN disagrees too
                return False
    return True


@wp.kernel
def greedy_kept_kernel(p: wp.array2d(dtype=wp.vec3d), order: wp.array2d(dtype=wp.int32), worth: wp.array2d(dtype=wp.int32),
                       count: int, window: int, samples: int, limit: wp.float64, kept: wp.array2d(dtype=wp.int32)):
    """``kept`` (all ones on entry): each strand's interior points tried in ``order`` wherever ``worth``,
    each left out when the curve without it agrees with the full one over the segments it changes
    (from the second kept point before it to the second after; the whole strand where those span
    more than ``window`` segments)."""
    strand = wp.tid()
    for r in range(count - 2):
        if worth[strand, r] == 0:
            continue
        j = order[strand, r]
        a = j - 1
        while kept[strand, a] == 0:
            a -= 1
        b = j + 1
        while kept[strand, b] == 0:
            b += 1
        a2 = wp.max(a - 1, 0)
        while a2 > 0 and kept[strand, a2] == 0:
            a2 -= 1
        b2 = wp.min(b + 1, count - 1)
        while b2 < count - 1 and kept[strand, b2] == 0:
            b2 += 1
        first = wp.clamp(a2, 0, count - 1 - window)
        width = window
        if b2 - a2 > window:
            first = 0
            width = count - 1
        kept[strand, j] = 0
        if not window_agrees(p, kept, strand, count, first, width, samples, limit):
            kept[strand, j] = 1
