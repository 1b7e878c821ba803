"""Grooms from a ``HairSpec``: scalp guides and children, eyebrows, facial hair.

A scalp groom is grown in two passes (the way Blender's and Houdini's grooming tools work):

1. guides (about one strand in 20) grown segment by segment from Poisson-disk roots, with gravity
   droop and a push-out from the body and the garments after every segment (``grow_guides``);
2. children on their own Poisson-disk roots, each the inverse-distance blend of its three nearest
   guides' shapes (never across the parting or between the two braids), clumped toward its nearest
   guide, wound into its own curl helix, frizzed and pushed out (``interpolate_children``).

Eyebrows and facial hair are short, so every strand is grown directly like a guide. A last pass
(``collide_points``) pushes every point of every groom out of the body and from behind the
garments. Everything random comes from ``numpy.random.default_rng(seed)`` and Warp's seeded RNG.

Strands stay on the device from growth to the penetration measure; each groom is copied to the
host once, at the end. ``Hair.phases`` records the seconds of each phase (the device synchronised
at its end): ``roots`` (Poisson-disk roots of every groom), ``guides`` (scalp guides, eyebrows and
facial hair, all grown strand by strand), ``children`` (nearest guides, blend weights,
interpolation), ``collide`` (the trim and the last collision pass) and ``report`` (the penetration measure
and the copy to the host).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from tailor_warp.errors import InvalidParameterError, unknown_name_error
from tailor_warp.hair.color import melanin_from_color
from tailor_warp.hair.regions import PART_OFFSET_M, face_frame, hairline_density, region_faces, skin_vertices, tie_points, whorl
from tailor_warp.hair.roots import Roots, poisson_disk_roots
from tailor_warp.hair.styles import (
    CURLS,
    DENSITIES,
    EYEBROWS,
    FACIAL,
    GUIDE_FRACTION,
    MIN_GUIDES,
    ROOT_WIDTH_M,
    STYLES,
    TIP_WIDTH_FRACTION,
    FaceGroom,
    HairStyle,
    effective_style,
    nominal_length,
    points_per_strand,
)
from tailor_warp.spec import HairSpec
from tailor_warp.types import Body, Garment, Groom, Hair

NEAREST_GUIDES = 3
CHILD_CLEARANCE_M = 0.0012
FACE_CLEARANCE_M = 0.0004
SHEET_BAND_M = 0.04  # a point this far behind a garment face still counts as covered by it
SIMILAR_SHAPE_M = 0.015  # guides whose shapes differ by this much (mean point distance) barely blend
GUIDE_STEP_M = 0.012  # guides are grown in steps of at most this (steering needs small steps)
PENETRATION_BOUND_M = 0.005  # the penetration query searches closest points this far outside


def grow_hair(spec: HairSpec, body: Body, garments: list[Garment] | tuple = (), density: str = "preview", seed: int = 0,
              device: str | None = None, strands: int | None = None) -> Hair:
    """Every groom ``spec`` asks for, grown on ``body`` clear of it and of ``garments``.

    ``density`` is ``preview`` or ``render`` (``styles.DENSITIES``); ``strands`` overrides its scalp
    strand count (and scales the face grooms alike).
    """
    import warp as wp

    from tailor_warp.devices import resolve_device

    if density not in DENSITIES:
        raise unknown_name_error("hair density", density, DENSITIES)
    if strands is not None and strands < 1:
        raise InvalidParameterError(f"hair strands={strands} is invalid: expected a positive count")
    device = resolve_device(device)
    started = time.perf_counter()
    phases = _Phases(device)
    rng = np.random.default_rng(seed)
    scale = 1.0 if strands is None else strands / DENSITIES[density][0]
    with wp.ScopedDevice(device):
        colliders = _Colliders(body, garments, device)
        grown: list[_Grown] = []
        style_name = effective_style(spec)
        length = nominal_length(spec)
        if length > 0.0:
            count = strands or DENSITIES[density][0]
            grown += _scalp_grooms(STYLES[style_name], length, body, colliders, density, count, rng, seed, phases)
        brow_count = max(40, int(EYEBROWS.strands[density] * min(scale, 1.0)))
        grown.append(_face_groom("Eyebrows", EYEBROWS, body, colliders, brow_count, rng, phases))
        if spec.facial_hair != "none":
            kind = FACIAL[spec.facial_hair]
            grown.append(_face_groom("FacialHair", kind, body, colliders, max(50, int(kind.strands[density] * scale)), rng, phases))
        with phases("collide"):
            for strands_ in grown:
                clearance = CHILD_CLEARANCE_M if strands_.region == "scalp" else FACE_CLEARANCE_M
                strands_.points = colliders.settled(strands_.points, strands_.lengths, clearance)
        with phases("report"):
            penetration = _penetration(grown, colliders)
            grooms = [_groom(g, spec.color_rgb, rng) for g in grown]
    seconds = time.perf_counter() - started
    return Hair(spec, style_name, density, seed, device, grooms, seconds, penetration, phases.seconds)


class _Phases:
    """Seconds per named phase, each closed by a device synchronise so that GPU work is counted in
    the phase that launched it."""

    def __init__(self, device: str) -> None:
        self.device = device
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        import warp as wp

        started = time.perf_counter()
        yield
        wp.synchronize_device(self.device)
        self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - started


@dataclass
class _Grown:
    """A groom while it grows: its points still a Warp array on the device, its target lengths."""

    name: str
    points: object  # wp.array2d(dtype=wp.vec3), (S, P)
    lengths: np.ndarray  # (S,)
    roots: Roots
    purpose: str
    region: str


def _penetration(grown: list[_Grown], colliders: _Colliders) -> float:
    """The deepest any strand point lies inside the body, measured on the device by the collision
    loss's own closest-point query (not the push-out that placed the points). The query is bounded:
    a point farther outside than the bound is not searched (it is not inside), one inside is."""
    import warp as wp

    from tailor_warp.kernels.collision import query_closest
    from tailor_warp.kernels.hair import deepest_inside

    depth = wp.zeros(1, dtype=wp.float32)
    for g in grown:
        if g.points.shape[0] == 0:
            continue
        points = g.points.flatten()
        for part in (colliders.body, colliders.inner):
            closest, signs = query_closest(points, part, bound=PENETRATION_BOUND_M)
            wp.launch(deepest_inside, len(points), inputs=[points, closest, signs, depth])
    return float(depth.numpy()[0])


class _Colliders:
    """The body's BVH and one BVH of all garments (with each face's outward sign), built once."""

    def __init__(self, body: Body, garments, device: str) -> None:
        import warp as wp

        from tailor_warp.kernels import body_mesh, closest_points

        self.device = device
        # the skin apart from the eyeballs and the tongue: the closest point on an eyeball would sign
        # a point inside the brow "outside"; each closed part is pushed out of on its own
        on_skin = skin_vertices(body)[body.faces].all(axis=1)
        self.body = body_mesh(body.vertices, body.faces[on_skin], device=device, sign="normal")
        self.inner = body_mesh(body.vertices, body.faces[~on_skin], device=device, sign="normal")
        self.has_sheet = int(len(garments) > 0)
        if garments:
            offsets = np.cumsum([0] + [len(g.vertices) for g in garments])[:-1]
            vertices = np.concatenate([np.asarray(g.vertices, dtype=np.float64) for g in garments])
            faces = np.concatenate([np.asarray(g.faces, dtype=np.int64) + o for g, o in zip(garments, offsets)])
            corners = vertices[faces]
            normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
            centre = corners.mean(axis=1)
            closest, _ = closest_points(centre, self.body)
            # each garment's faces are consistently wound; its outside is where most of them face
            # away from the body (not face by face: a collar pressed into the skin would flip)
            away = np.einsum("nd,nd->n", normal, centre - closest) >= 0.0
            garment_of = np.repeat(np.arange(len(garments)), [len(g.faces) for g in garments])
            outward = np.array([away[garment_of == k].mean() >= 0.5 for k in range(len(garments))])
            flip = np.where(outward[garment_of], 1.0, -1.0)
        else:  # a degenerate one-triangle sheet far away, never queried (has_sheet = 0)
            vertices = np.array([[0.0, -100.0, 0.0], [1.0, -100.0, 0.0], [0.0, -100.0, 1.0]])
            faces = np.array([[0, 1, 2]])
            flip = np.ones(1)
        self.sheet = wp.Mesh(points=wp.array(vertices.astype(np.float32), dtype=wp.vec3),
                             indices=wp.array(faces.astype(np.int32).ravel(), dtype=wp.int32))
        self.flip = wp.array(flip.astype(np.float32), dtype=wp.float32)

    def args(self) -> list:
        return [self.body.mesh.id, self.inner.mesh.id, self.sheet.id, self.flip, self.has_sheet]

    def settled(self, points, lengths: np.ndarray, clearance: float):
        """Warp ``points`` (S, P) trimmed to ``lengths``, then pushed out, on the device. One round:
        the trim gives each strand its exact length, and the push-out after it changes the lengths
        of long straight to coily grooms by under 2 % (two more rounds gained nothing)."""
        import warp as wp

        from tailor_warp.kernels.hair import collide_points, trimmed_to_length

        trimmed = wp.empty_like(points)
        wp.launch(trimmed_to_length, dim=points.shape[0], inputs=[points, _f32(lengths)], outputs=[trimmed])
        wp.launch(collide_points, dim=points.shape, inputs=[*self.args(), clearance, SHEET_BAND_M, trimmed])
        return trimmed


def _scalp_grooms(style: HairStyle, length: float, body: Body, colliders: _Colliders, density: str, count: int,
                  rng: np.random.Generator, seed: int, phases: _Phases) -> list[_Grown]:
    import warp as wp

    from tailor_warp.kernels.hair import (
        GATHER_BRAIDS,
        GATHER_BUN,
        GATHER_NONE,
        GATHER_PONYTAIL,
        grow_guides,
        interpolate_children,
        shape_similar_weights,
    )

    device = colliders.device
    with phases("roots"):
        region = "crest" if style.region == "crest" else "scalp"
        faces = region_faces(body, region)
        keep = None if region == "crest" else (lambda p: hairline_density(body, p))
        n_guides = style.guides or max(MIN_GUIDES, round(count * GUIDE_FRACTION))
        guide_roots = poisson_disk_roots(body.vertices, body.faces, faces, n_guides, rng, device=device)
        child_roots = poisson_disk_roots(body.vertices, body.faces, faces, count, rng, keep=keep, device=device)
        count = len(child_roots.points)
    gather = {"none": GATHER_NONE, "ponytail": GATHER_PONYTAIL, "bun": GATHER_BUN, "braids": GATHER_BRAIDS}[style.gather]

    with phases("guides"):  # one length (the longest a child may take), small steps
        guide_length = length * (1.0 + style.length_spread)
        guide_points = int(min(160, max(points_per_strand(density, length, style.curl), np.ceil(guide_length / GUIDE_STEP_M) + 1)))
        ties = tie_points(body, style.gather) if style.gather != "none" else np.zeros((1, 3))
        guide_side = _sides(guide_roots.points, style)
        tie_of = (guide_side < 0).astype(np.int32) if style.gather == "braids" else np.zeros(n_guides, dtype=np.int32)
        tail = np.array([0.0, -0.55, -0.83]) if style.gather != "braids" else np.array([0.0, -1.0, -0.15])
        tail /= np.linalg.norm(tail)
        guides = wp.zeros((n_guides, guide_points), dtype=wp.vec3)
        wp.launch(grow_guides, dim=n_guides, inputs=[
            *colliders.args(),
            _vec3(guide_roots.points), _vec3(_first_directions(guide_roots, style, body)),
            _f32(np.full(n_guides, guide_length)), _f32(rng.uniform(*style.volume_m, n_guides)),
            float(style.droop), SHEET_BAND_M, gather, wp.array(tie_of, dtype=wp.int32), _vec3(ties), wp.vec3(*tail),
            *_face_box(body, style.clear_face),
            _f32(rng.uniform(0.01, 0.028, n_guides)), _f32((np.arange(n_guides) % 3) * 2.0 * np.pi / 3.0),
        ], outputs=[guides])
        guide_np = guides.numpy()
        arcs = np.concatenate([np.zeros((n_guides, 1)), np.cumsum(np.linalg.norm(np.diff(guide_np, axis=1), axis=2), axis=1)], axis=1)

    with phases("children"):
        nearest, weights = _nearest_guides(child_roots.points, guide_roots.points, _sides(child_roots.points, style), guide_side)
        if style.gather != "none":  # gathered guides cross and coil: blending them would cut corners
            weights = np.eye(NEAREST_GUIDES)[np.zeros(count, dtype=np.int64)]
        nearest, weights = wp.array(nearest.astype(np.int32), dtype=wp.int32), _f32(weights)
        if style.gather == "none":
            wp.launch(shape_similar_weights, dim=count, inputs=[guides, nearest, SIMILAR_SHAPE_M], outputs=[weights])
        curl = CURLS[style.curl]
        points = points_per_strand(density, length, style.curl)
        if style.gather != "none":  # coils and weaves need the guides' finer steps
            points = guide_points
        child_lengths = length * (1.0 + rng.uniform(-style.length_spread, style.length_spread, count))
        children = wp.zeros((count, points), dtype=wp.vec3)
        wp.launch(interpolate_children, dim=count, inputs=[
            *colliders.args(), guides, _f32(arcs), _vec3(child_roots.points), _vec3(child_roots.normals),
            nearest, weights, _f32(child_lengths),
            _f32(rng.uniform(*curl.radius_m, count)), _f32(rng.uniform(*curl.period_m, count)),
            _f32(rng.uniform(0.0, 2.0 * np.pi, count)), *_face_box(body, style.clear_face),
            float(style.clump), float(style.rope_radius_m), float(style.frizz_m),
            CHILD_CLEARANCE_M, SHEET_BAND_M, int(seed) & 0x7FFFFFFF,
        ], outputs=[children])
    return [
        _Grown("Scalp", children, child_lengths, child_roots, "render", "scalp"),
        _Grown("ScalpGuides", guides, np.full(n_guides, guide_length), guide_roots, "guide", "scalp"),
    ]


def _face_groom(name: str, kind: FaceGroom, body: Body, colliders: _Colliders, count: int, rng: np.random.Generator,
                phases: _Phases) -> _Grown:
    import warp as wp

    from tailor_warp.kernels.hair import GATHER_NONE, grow_guides

    with phases("roots"):
        faces = np.unique(np.concatenate([region_faces(body, r) for r in kind.regions]))
        roots = poisson_disk_roots(body.vertices, body.faces, faces, count, rng, device=colliders.device)
        roots = _outside_inner_parts(roots, colliders)
        count = len(roots.points)
    with phases("guides"):
        lengths = kind.length_m * (1.0 + rng.uniform(-kind.length_spread, kind.length_spread, count))
        n_points = 4 if kind.length_m < 0.005 else (6 if kind.length_m < 0.02 else 10)
        out = wp.zeros((count, n_points), dtype=wp.vec3)
        zeros = np.zeros(count)
        wp.launch(grow_guides, dim=count, inputs=[
            *colliders.args(), _vec3(roots.points), _vec3(_face_directions(roots, kind, body)), _f32(lengths),
            _f32(np.full(count, FACE_CLEARANCE_M)), float(kind.droop), SHEET_BAND_M, GATHER_NONE,
            wp.zeros(count, dtype=wp.int32), _vec3(np.zeros((1, 3))), wp.vec3(0.0, -1.0, 0.0), *_face_box(body, False),
            _f32(zeros), _f32(zeros),
        ], outputs=[out])
    return _Grown(name, out, lengths, roots, "render", "brow" if name == "Eyebrows" else "face")


def _outside_inner_parts(roots: Roots, colliders: _Colliders) -> Roots:
    """The roots not inside an eyeball (the eyeballs poke through the skin under the brows)."""
    from tailor_warp.kernels import signed_distance

    keep = signed_distance(roots.points, colliders.inner) > 0.0
    return Roots(roots.points[keep], roots.faces[keep], roots.normals[keep])


def _groom(grown: _Grown, color, rng: np.random.Generator) -> Groom:
    """The finished groom on the host: points, tapered widths, pigment per strand."""
    points = grown.points.numpy()
    melanin, redness = melanin_from_color(color)
    jitter = rng.normal(1.0, 0.04, len(points))  # strand-to-strand pigment variation (est.)
    taper = np.linspace(1.0, TIP_WIDTH_FRACTION, points.shape[1])
    return Groom(
        name=grown.name,
        points=points.astype(np.float32),
        lengths=np.asarray(grown.lengths, dtype=np.float32),
        root_faces=grown.roots.faces,
        widths=(ROOT_WIDTH_M * taper).astype(np.float32),
        color_rgb=tuple(float(c) for c in color),
        melanin=np.clip(melanin * jitter, 0.0, 1.0).astype(np.float32),
        melanin_redness=np.full(len(points), redness, dtype=np.float32),
        purpose=grown.purpose,
        region=grown.region,
    )


def _face_box(body: Body, clear: bool) -> tuple:
    """(min, max) corners of the box in front of the face that guides are kept out of: from 1.4
    drops under the nose up to the brows, 1.8 drops either side of the midline, in front of the
    eyes' depth less 1.5 drops. Empty (min above max) when ``clear`` is false."""
    import warp as wp

    if not clear:
        return wp.vec3(1.0, 1.0, 1.0), wp.vec3(-1.0, -1.0, -1.0)
    f = face_frame(body)
    eyes_z = float(body.skeleton.rest_world[body.skeleton.joint_names.index("eye_L"), 2, 3])
    lo = wp.vec3(-1.8 * f.drop, float(f.nose[1]) - 1.4 * f.drop, eyes_z - 1.5 * f.drop)
    hi = wp.vec3(1.8 * f.drop, f.eye_y + 0.5 * f.drop, 1.0)
    return lo, hi


def _sides(points: np.ndarray, style: HairStyle) -> np.ndarray:
    """Which side of the parting (or which braid) each root is on: +1 or -1, or 0 where none."""
    if style.gather == "braids":
        return np.where(points[:, 0] >= 0.0, 1, -1)
    if style.comb == "part":
        return np.where(points[:, 0] >= PART_OFFSET_M, 1, -1)
    return np.zeros(len(points), dtype=np.int64)


def _nearest_guides(roots: np.ndarray, guide_roots: np.ndarray, sides: np.ndarray, guide_sides: np.ndarray):
    """(nearest (C, K) guide indices, weights (C, K)): inverse-square-distance weights of the K
    nearest guides on the child's own side of the parting."""
    from scipy.spatial import cKDTree

    nearest = np.zeros((len(roots), NEAREST_GUIDES), dtype=np.int64)
    distance = np.zeros((len(roots), NEAREST_GUIDES))
    for side in np.unique(sides):
        mine = np.flatnonzero(sides == side)
        pool = np.flatnonzero(guide_sides == side)
        if len(pool) == 0:
            pool = np.arange(len(guide_roots))
        k = min(NEAREST_GUIDES, len(pool))
        d, i = cKDTree(guide_roots[pool]).query(roots[mine], k=k, workers=-1)
        d, i = d.reshape(len(mine), k), i.reshape(len(mine), k)
        nearest[mine] = pool[np.pad(i, ((0, 0), (0, NEAREST_GUIDES - k)), mode="edge")]
        distance[mine] = np.pad(d, ((0, 0), (0, NEAREST_GUIDES - k)), mode="edge")
    weights = 1.0 / (distance + 1e-4) ** 2
    return nearest, weights / weights.sum(axis=1, keepdims=True)


def _tangent(normals: np.ndarray, direction: np.ndarray) -> np.ndarray:
    t = direction - np.einsum("nd,nd->n", direction, normals)[:, None] * normals
    length = np.linalg.norm(t, axis=1, keepdims=True)
    fallback = np.cross(normals, [1.0, 0.0, 0.0])
    t = np.where(length > 1e-6, t / np.maximum(length, 1e-12), fallback)
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def _first_directions(roots: Roots, style: HairStyle, body: Body) -> np.ndarray:
    """Each root's first growth direction: ``lift`` of the normal, the rest along the comb."""
    p, n = roots.points, roots.normals
    if style.comb == "radial":
        comb = p - whorl(body)
    elif style.comb == "back":
        comb = np.broadcast_to([0.0, -0.3, -1.0], p.shape).copy()
    else:  # away from the parting on top and in front, straight down behind
        side = np.where(p[:, 0] >= PART_OFFSET_M, 1.0, -1.0)
        top = np.clip((p[:, 2] - face_frame(body).head[2] + 0.04) / 0.08, 0.0, 1.0)
        comb = np.stack([side * top, -0.4 - 0.6 * (1.0 - top), -0.5 * top], axis=1)
    d = style.lift * n + (1.0 - style.lift) * _tangent(n, comb)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _face_directions(roots: Roots, kind: FaceGroom, body: Body) -> np.ndarray:
    p, n = roots.points, roots.normals
    if kind.comb == "lateral":  # brows: out from the nose and a little up
        comb = np.stack([np.sign(p[:, 0]), np.full(len(p), 0.35), np.zeros(len(p))], axis=1)
    else:  # beards: down, and out from the chin's front
        f = face_frame(body)
        comb = np.stack([0.3 * np.sign(p[:, 0]), np.full(len(p), -1.0), 0.2 * np.sign(p[:, 2] - f.head[2])], axis=1)
    d = kind.lift * n + (1.0 - kind.lift) * _tangent(n, comb)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _vec3(a: np.ndarray):
    import warp as wp

    return wp.array(np.asarray(a, dtype=np.float32).reshape(-1, 3), dtype=wp.vec3)


def _f32(a: np.ndarray):
    import warp as wp

    return wp.array(np.asarray(a, dtype=np.float32), dtype=wp.float32)
