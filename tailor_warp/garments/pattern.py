"""Our sewing-pattern description: panels with named edges, seams, placements, boundary labels.

A pattern describes the *left half* of a symmetric garment (the body's left is +X), the way a
paper pattern is drawn: a panel that crosses the body's midline is cut "on the fold", so only its
left half is drawn and its ``fold`` edge lies on the line u = 0; a panel that sits wholly on one
side (a sleeve, a trouser leg) is drawn once for the left side. Expanding the pattern mirrors
everything onto the right (see :mod:`tailor_warp.garments.stitch`).

Panel coordinates ``(u, v)`` are meters, drawn as seen from outside the garment, ``v`` up along
the grain, outlines counter-clockwise (so the panel's normal points out of the body). A panel's
:class:`Placement` says how its 2D outline wraps around a body part (see
:mod:`tailor_warp.garments.placement`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tailor_warp.errors import InvalidParameterError
from tailor_warp.mesh import points_in_polygon

# Bézier curves are sampled this densely before arc-length resampling: fine enough that the
# resampled points lie within a fraction of a millimetre of the true curve.
_DENSE = 256


@dataclass
class Edge:
    """A straight edge (2 control points) or a quadratic (3) or cubic (4) Bézier curve, in meters."""

    name: str
    controls: np.ndarray  # (2..4, 2)

    def __post_init__(self) -> None:
        self.controls = np.asarray(self.controls, dtype=np.float64)
        if self.controls.ndim != 2 or self.controls.shape[1] != 2 or not 2 <= len(self.controls) <= 4:
            raise InvalidParameterError(
                f"edge {self.name!r} has control points of shape {self.controls.shape}: expected 2 to 4 points (u, v)"
            )

    @property
    def start(self) -> np.ndarray:
        return self.controls[0]

    @property
    def end(self) -> np.ndarray:
        return self.controls[-1]

    def dense(self) -> np.ndarray:
        """The curve sampled at ``_DENSE + 1`` parameter values, ends included."""
        t = np.linspace(0.0, 1.0, _DENSE + 1)[:, None]
        c = self.controls
        if len(c) == 2:
            return (1 - t) * c[0] + t * c[1]
        if len(c) == 3:
            return (1 - t) ** 2 * c[0] + 2 * (1 - t) * t * c[1] + t**2 * c[2]
        return (1 - t) ** 3 * c[0] + 3 * (1 - t) ** 2 * t * c[1] + 3 * (1 - t) * t**2 * c[2] + t**3 * c[3]

    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.dense(), axis=0), axis=1).sum())

    def resampled(self, segments: int) -> np.ndarray:
        """``segments + 1`` points at equal arc-length steps, ends included."""
        dense = self.dense()
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
        s = np.linspace(0.0, arc[-1], segments + 1)
        return np.stack([np.interp(s, arc, dense[:, 0]), np.interp(s, arc, dense[:, 1])], axis=1)


@dataclass
class Placement:
    """How a panel wraps around a body part (the left one; the right side is its mirror).

    ``part`` is ``"torso"``, ``"arm"`` or ``"leg"``. The panel's ``v`` runs along the part's axis
    (up: for arms from the wrist toward the shoulder) with ``v = 0`` at axis level ``v0``
    (torso: height above the floor; arm: distance from the shoulder joint, negative toward the
    wrist; leg: height above the floor).

    ``anchor="center"``: the line u = 0 sits at ``turn`` around the part (0 front, 0.25 the
    body's left side, 0.5 back; for an arm 0.25 is its top) and u is arc length around the ring:
    an isometric wrap. ``anchor="span"``: the panel's horizontal extent at each level is spread
    over the ring arc from ``turn`` to ``turn_end``. Either way the ring's girth at each level is
    interpolated from ``girths`` at ``levels`` (axis levels). Legs with ``hip_blend = (low, high)``
    blend from the leg ring below ``low`` into the hip ring above ``high`` (girths ``hip_girths``
    at ``hip_levels``, arc ``hip_turns``): trousers above the crotch.

    ``anchor="cone"``: the panel is a piece of an annulus around the point (0, ``apex``) and
    wraps, exactly, a cone around the torso axis whose tip is at height ``apex_height`` and whose
    radius grows by ``spread`` per meter of slant (a flared skirt); u = 0 sits at ``turn``. With
    ``flutes`` the panel hangs in that many folds around the body instead: each ring of the
    annulus (radius ``rho`` about the apex) keeps its length on a wavy ring whose mean radius grows
    only by ``hang`` per meter of slant below the top edge (at radius ``top_rho``), and the rings
    drop by the slant that slope leaves, so a skirt cut wider than a cone that clears the hips
    hangs as fabric does.

    An arm panel follows the arm's axis bent at the elbow; with ``bone`` ``"upper"`` (``"lower"``)
    it follows the upper arm's (forearm's) straight line past the elbow instead: the two pieces of
    a sleeve cut at the elbow.
    """

    part: str
    anchor: str = "center"
    turn: float = 0.0
    turn_end: float = 0.0
    v0: float = 0.0
    levels: np.ndarray = field(default_factory=lambda: np.zeros(0))
    girths: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hip_blend: tuple[float, float] | None = None
    hip_levels: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hip_girths: np.ndarray = field(default_factory=lambda: np.zeros(0))
    hip_turns: tuple[float, float] = (0.0, 0.25)
    apex: float = 0.0
    apex_height: float = 0.0
    spread: float = 0.0
    hang: float = 0.0
    flutes: int = 0
    top_rho: float = 0.0
    bone: str = ""


@dataclass
class Panel:
    """A closed counter-clockwise outline of named edges, each ending where the next begins."""

    name: str
    edges: list[Edge]
    placement: Placement
    fold: str | None = None  # name of the edge on u = 0 for a panel cut on the fold

    def __post_init__(self) -> None:
        for a, b in zip(self.edges, self.edges[1:] + self.edges[:1]):
            if np.linalg.norm(a.end - b.start) > 1e-9:
                raise InvalidParameterError(
                    f"panel {self.name!r}: edge {a.name!r} ends at {a.end.tolist()} but the next edge {b.name!r} "
                    f"starts at {b.start.tolist()}: expected a closed outline"
                )
        if self.fold is not None:
            fold = self.edge(self.fold)
            if np.abs(fold.controls[:, 0]).max() > 1e-9:
                raise InvalidParameterError(f"panel {self.name!r}: fold edge {self.fold!r} does not lie on u = 0")
        if self.signed_area() <= 0:
            raise InvalidParameterError(f"panel {self.name!r} outline is clockwise or empty: expected counter-clockwise")
        if _self_intersects(np.concatenate([e.dense()[:-1:8] for e in self.edges])):
            raise InvalidParameterError(f"panel {self.name!r} outline crosses itself: expected a simple closed outline")

    def edge(self, name: str) -> Edge:
        for e in self.edges:
            if e.name == name:
                return e
        raise InvalidParameterError(f"panel {self.name!r} has no edge {name!r}: edges are {[e.name for e in self.edges]}")

    def dense_outline(self) -> np.ndarray:
        """The closed outline (N, 2), every edge sampled densely, each shared corner once."""
        return np.concatenate([e.dense()[:-1] for e in self.edges])

    def signed_area(self) -> float:
        p = self.dense_outline()
        return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


@dataclass
class Seam:
    """Two edges sewn together, each named ``(panel, edge)``; their directions are matched in 3D.

    An edge sewn to itself is sewn to its own mirror image (a trouser leg's crotch curve to the
    other leg's).
    """

    a: tuple[str, str]
    b: tuple[str, str]


@dataclass
class Dart:
    """A dart: a wedge sewn closed so a flat panel takes a doubly curved shape (trousers' back over the seat).

    It runs from the point a fraction ``at`` of the way along ``edge`` of ``panel`` straight along the
    grain into the panel, ``depth`` meters long. It is cut as a slit with no intake: the panel's
    shape at build is the same without it, and each flatten of the fitted or draped shape
    (:mod:`tailor_warp.flatten`) opens it as wide as that shape needs, as a tailor takes in a dart
    on the body it is fitted to.
    """

    panel: str
    edge: str
    at: float
    depth: float

    def line(self, panel: Panel) -> tuple[np.ndarray, np.ndarray]:
        """The dart's start on its edge and its tip, in ``panel``'s coordinates."""
        dense = panel.edge(self.edge).dense()
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
        start = np.array([np.interp(self.at * arc[-1], arc, dense[:, k]) for k in range(2)])
        inward = 1.0 if panel.dense_outline()[:, 1].mean() > start[1] else -1.0  # along the grain, into the panel
        return start, start + [0.0, inward * self.depth]


@dataclass
class Pattern:
    """A garment's half pattern: panels, seams, and the label of every edge left open.

    ``boundaries`` maps an open edge ``(panel, edge)`` to its label (``hem``, ``neck``, ``cuff``,
    ``waist``, ``armhole``...). Labels of edges on one-sided panels get ``_left``/``_right`` when
    the pattern is mirrored (``cuff_left``); those of fold panels close around the body (``hem``).
    ``darts`` are mirrored with their panels.
    """

    name: str
    category: str
    panels: list[Panel]
    seams: list[Seam]
    boundaries: dict[tuple[str, str], str]
    design: dict[str, float] = field(default_factory=dict)
    darts: list[Dart] = field(default_factory=list)

    def panel(self, name: str) -> Panel:
        for p in self.panels:
            if p.name == name:
                return p
        raise InvalidParameterError(f"pattern {self.name!r} has no panel {name!r}")

    def __post_init__(self) -> None:
        used: dict[tuple[str, str], str] = {}
        for seam in self.seams:
            for ref in {seam.a, seam.b}:  # an edge sewn to itself is sewn to its mirror twin
                self.panel(ref[0]).edge(ref[1])
                if ref in used:
                    raise InvalidParameterError(f"pattern {self.name!r}: edge {ref} is sewn twice")
                used[ref] = "seam"
        for ref in self.boundaries:
            self.panel(ref[0]).edge(ref[1])
            if ref in used:
                raise InvalidParameterError(f"pattern {self.name!r}: edge {ref} is both sewn and open")
        for p in self.panels:
            for e in p.edges:
                ref = (p.name, e.name)
                if e.name != p.fold and ref not in used and ref not in self.boundaries:
                    raise InvalidParameterError(f"pattern {self.name!r}: edge {ref} is neither sewn nor labelled open")
        for dart in self.darts:
            panel = self.panel(dart.panel)
            panel.edge(dart.edge)
            if not (0.0 < dart.at < 1.0 and dart.depth > 0.0):
                raise InvalidParameterError(f"pattern {self.name!r}: dart on {dart.panel}.{dart.edge} at {dart.at} with depth {dart.depth} m: "
                                            "expected 0 < at < 1 and a positive depth")
            if not points_in_polygon(dart.line(panel)[1][None], panel.dense_outline())[0]:
                raise InvalidParameterError(f"pattern {self.name!r}: the dart on {dart.panel}.{dart.edge} is {dart.depth} m deep, "
                                            "deeper than the panel: expected its tip inside the panel")


def _self_intersects(ring: np.ndarray) -> bool:
    """Whether any two non-adjacent segments of the closed polyline ``ring`` cross."""
    a, b = ring, np.roll(ring, -1, axis=0)
    d = b - a

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    ab = a[None, :, :] - a[:, None, :]  # from segment i's start to segment j's start
    denom = cross(d[:, None, :], d[None, :, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(ab, d[None, :, :]) / denom
        u = cross(ab, d[:, None, :]) / denom
    n = len(ring)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    apart = (np.abs(i - j) > 1) & (np.abs(i - j) < n - 1)
    return bool((apart & (denom != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)).any())


def line(name: str, a, b) -> Edge:
    return Edge(name, np.array([a, b], dtype=np.float64))


def curve(name: str, *controls) -> Edge:
    return Edge(name, np.array(controls, dtype=np.float64))
