"""Registration of a foreign garment: from where its author modelled it to where this body wears it.

A garment made in another program for another body comes in in its own pose and place: centred
anywhere, arms in a T-pose or an A-pose at some other angle, legs apart. After units, up axis and
facing (:mod:`tailor_warp.garments.importer`), registration

1. finds its openings as boundary loops (libigl) and names them by where they are: the highest is
   the neck (the waist of a bottom), the lowest the hem, those far to the sides cuffs, and the
   two lowest of a bottom whose centres sit apart trouser hems;
2. moves it so its openings sit on the body's landmarks: the neck opening's centre on the neck
   base (a top, a dress), the waist opening's on the waist (a bottom), centred in x between its
   cuffs or leg hems where it has two;
3. turns each sleeve (leg) about the body's shoulder (hip) joint from the garment's limb angle to
   the body's, the way a garment is unposed by skinning: each vertex turns by the angle times its
   weight, which rises from 0 at the joint to 1 a ramp further along the limb and falls off
   away from the limb's axis, so the torso stays where it is and the armhole blends.

4. relaxes it onto the body with its edges pulled back to their modelled lengths
   (:func:`relaxed_to_source`), which the pose change compressed at the underarms.

The NJF fit then does the rest. Where the garment's UVs are its sewing pattern (pattern-based
tools export them so, in millimetres or meters), :func:`sewing_pattern` finds it from the ratio
of 3D to UV edge lengths: one ratio over every UV chart (a panel), a metric unit, and then the
pattern is kept as the garment's metric pattern and its charts as its panels.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass

import numpy as np

from tailor_warp.errors import InvalidMeshError
from tailor_warp.types import Body

log = logging.getLogger(__name__)

# m along the limb over which a vertex's weight rises from 0 to 1. A T-pose shirt's sleeves turned
# 61-77 degrees onto the arms squashed underarm corners to 3.5-4.1 degrees with 0.10-0.15 m; at
# 0.2 m they kept 17 degrees but the underarm still drew 10 % strain in simcheck's drape (limit
# 8 %), at 0.3 m the same shirt fitted on the same body was READY.
LIMB_RAMP = 0.3
LIMB_REACH = 2.0  # a vertex farther from the limb's axis than this many cuff radii (plus the falloff) does not turn
RADIAL_FALLOFF = 0.1  # m over which the weight falls to 0 away from the limb's axis
# m: a vertex this close to another's mirror image is its partner. Partners are found on the garment
# as modelled, where its author's symmetry is exact: after the relaxation onto a body (itself not
# quite symmetric) a third of a T-pose shirt's vertices were more than 3 mm from any mirror image,
# and without a complete mirror map the fit's L_sym falls back to the sample Chamfer, whose pull
# at the open edges drew a pattern skirt's hem up 32 cm over 600 iterations
MIRROR_TOLERANCE = 0.003
PATTERN_SPREAD = 0.05  # 3D/UV edge-length ratios within 5 % (middle 80 % of edges) are one scale
PATTERN_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}  # what a UV unit can be in meters


def openings(faces: np.ndarray) -> list[np.ndarray]:
    """The garment's boundary loops (libigl), each an ordered vertex array."""
    import igl

    f = np.asarray(faces, dtype=np.int64)
    if not igl.is_edge_manifold(f)[0]:
        raise InvalidMeshError("the garment has edges shared by more than two faces: expected a manifold mesh")
    loops = igl.boundary_loop_all(f)
    return [np.asarray(loop, dtype=np.int64) for loop in loops if len(loop) >= 3]


def labelled_openings(vertices: np.ndarray, loops: list[np.ndarray], category: str) -> dict[str, list[np.ndarray]]:
    """Openings named by where they are (see the module docstring); anything else ``opening``."""
    out: dict[str, list[np.ndarray]] = {}
    if not loops:
        return out
    centers = np.array([vertices[loop].mean(axis=0) for loop in loops])
    top, bottom = int(np.argmax(centers[:, 1])), int(np.argmin(centers[:, 1]))
    width = float(vertices[:, 0].max() - vertices[:, 0].min())
    mid_x = 0.5 * float(vertices[:, 0].max() + vertices[:, 0].min())
    for i, (loop, c) in enumerate(zip(loops, centers)):
        side = "left" if c[0] > mid_x else "right"  # the body's left is +X
        if i == top:
            label = "waist" if category == "lower" else "neck"
        elif category != "upper" and c[1] - centers[bottom, 1] < 0.05 and abs(c[0] - mid_x) > 0.05:
            label = f"hem_{side}"  # a trouser leg
        elif i == bottom:
            label = "hem"
        elif category != "lower" and abs(c[0] - mid_x) > 0.3 * width:
            label = f"cuff_{side}"
        else:
            label = "opening"
        out.setdefault(label, []).append(loop)
    return out


def _center(vertices: np.ndarray, boundaries: dict[str, list[np.ndarray]], label: str) -> np.ndarray | None:
    loops = boundaries.get(label, [])
    return vertices[np.concatenate(loops)].mean(axis=0) if loops else None


def _body_center_z(body: Body, height: float) -> float:
    band = body.vertices[np.abs(body.vertices[:, 1] - height) < 0.02]
    band = band[np.abs(band[:, 0]) < 0.5 * body.measurements["shoulder_width"]]
    return float(0.5 * (band[:, 2].min() + band[:, 2].max()))


def aligned_to_landmarks(vertices: np.ndarray, boundaries: dict[str, list[np.ndarray]], body: Body, category: str) -> np.ndarray:
    """``vertices`` translated so the openings sit on the body's landmarks (module docstring, step 2).

    Without the opening it needs (a neckless top), the garment's bounding box is hung from the
    shoulders (the waist for a bottom), centred on the body's axis.
    """
    m = body.measurements
    pair = ("hem_left", "hem_right") if category == "lower" else ("cuff_left", "cuff_right")
    ends = [_center(vertices, boundaries, label) for label in pair]
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    x = 0.5 * (ends[0][0] + ends[1][0]) if all(e is not None for e in ends) else 0.5 * (lo[0] + hi[0])
    anchor_label, height = ("waist", m["waist_height"]) if category == "lower" else ("neck", m["neck_base_height"])
    anchor = _center(vertices, boundaries, anchor_label)
    floor = float(body.vertices[:, 1].min())
    target_z = _body_center_z(body, floor + (m["hip_height"] if category == "lower" else m["bust_height"]))
    if anchor is None:
        top = m["waist_height"] + 0.02 if category == "lower" else m["shoulder_height"] + 0.03
        return vertices + np.array([-x, floor + top - hi[1], target_z - 0.5 * (lo[2] + hi[2])])
    # the opening's height on the landmark; depth: the garment's box centred on the body's
    return vertices + np.array([-x, floor + height - anchor[1], target_z - 0.5 * (lo[2] + hi[2])])


def _rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations by ``angle`` (N,) about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


@dataclass
class LimbTurn:
    """How one sleeve or leg was turned: its label, the angle (degrees) and how many vertices moved."""

    label: str
    degrees: float
    moved: int


def unposed_limbs(vertices: np.ndarray, boundaries: dict[str, list[np.ndarray]], body: Body,
                  category: str) -> tuple[np.ndarray, list[LimbTurn]]:
    """Sleeves (legs) turned about the shoulder (hip) joints onto the body's arms (legs) (step 3)."""
    lm = body.landmarks
    out = np.array(vertices, dtype=np.float64)
    turns: list[LimbTurn] = []
    limbs = ([("hem_left", "left"), ("hem_right", "right")] if category == "lower" else []) + \
        ([("cuff_left", "left"), ("cuff_right", "right")] if category != "lower" else [])
    for label, side in limbs:
        loops = boundaries.get(label, [])
        if len(loops) != 1:
            continue
        joint_name, middle, end = ("hip", "knee", "ankle") if label.startswith("hem") else ("shoulder_joint", "elbow", "wrist")
        pivot = np.asarray(lm[f"{joint_name}_{side}"], dtype=np.float64)
        cuff = vertices[loops[0]]
        tip = cuff.mean(axis=0)
        reach = float(np.linalg.norm(tip - pivot))
        if reach < 0.05:
            continue
        garment_dir = (tip - pivot) / reach
        body_dir = _point_along(np.stack([pivot, np.asarray(lm[f"{middle}_{side}"]), np.asarray(lm[f"{end}_{side}"])]), reach) - pivot
        body_dir /= np.linalg.norm(body_dir)
        axis = np.cross(garment_dir, body_dir)
        sin = float(np.linalg.norm(axis))
        angle = float(np.arctan2(sin, garment_dir @ body_dir))
        if sin < 1e-6:
            continue
        axis /= sin
        rel = vertices - pivot
        along = rel @ garment_dir
        radial = np.linalg.norm(rel - along[:, None] * garment_dir, axis=1)
        radius = float(np.linalg.norm(cuff - tip, axis=1).mean())
        weight = np.clip(along / LIMB_RAMP, 0.0, 1.0) * np.clip((LIMB_REACH * radius + RADIAL_FALLOFF - radial) / RADIAL_FALLOFF, 0.0, 1.0)
        weight = weight * weight * (3.0 - 2.0 * weight)  # smoothstep: the armhole blends without a crease
        moving = weight > 0
        rotated = np.einsum("nij,nj->ni", _rotation(axis, angle * weight[moving]), rel[moving]) + pivot
        out[moving] = rotated
        turns.append(LimbTurn(label, float(np.degrees(angle)), int(moving.sum())))
    return out, turns


def _point_along(polyline: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` along ``polyline`` from its start (its end, beyond it)."""
    for a, b in itertools.pairwise(polyline):
        length = float(np.linalg.norm(b - a))
        if distance <= length:
            return a + (b - a) * distance / length
        distance -= length
    return polyline[-1]


def registered(vertices: np.ndarray, faces: np.ndarray, body: Body, category: str) -> tuple[np.ndarray, dict[str, list[np.ndarray]]]:
    """``vertices`` (our frame, meters) aligned by their openings to ``body`` and unposed to its
    arms and legs, with the labelled openings."""
    boundaries = labelled_openings(vertices, openings(faces), category)
    placed = aligned_to_landmarks(vertices, boundaries, body, category)
    unposed, turns = unposed_limbs(placed, boundaries, body, category)
    for turn in turns:
        log.debug("registration: turned %s by %.1f deg (%d vertices)", turn.label, turn.degrees, turn.moved)
    # turning the limbs moves the cuffs and hems, not the neck or waist: the alignment stands
    return unposed, boundaries


def mirror_partners(vertices: np.ndarray) -> np.ndarray:
    """(V,) each vertex's mirror partner, -1 where it has none: the vertex nearest its mirror image
    about the garment's own mid-plane (x at the centre of its box), when that is within
    ``MIRROR_TOLERANCE`` and the two are each other's nearest (a vertex on the plane is its own)."""
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, dtype=np.float64)
    mid = 0.5 * float(v[:, 0].min() + v[:, 0].max())
    dist, partner = cKDTree(v).query(v * [-1.0, 1.0, 1.0] + [2.0 * mid, 0.0, 0.0])
    partner = np.where(dist < MIRROR_TOLERANCE, partner, -1)
    mutual = (partner >= 0) & (partner[np.maximum(partner, 0)] == np.arange(len(v)))
    return np.where(mutual, partner, -1).astype(np.int32)


def symmetrized(vertices: np.ndarray, mirror: np.ndarray) -> np.ndarray:
    """``vertices`` with every partnered pair made each other's mirror image about x = 0 (their mean)."""
    out = np.array(vertices, dtype=np.float64)
    has = mirror >= 0
    out[has] = 0.5 * (out[has] + out[mirror[has]] * [-1.0, 1.0, 1.0])
    return out


def relaxed_to_source(vertices: np.ndarray, faces: np.ndarray, source: np.ndarray, body: Body, device: str = "cpu",
                      mirror: np.ndarray | None = None) -> np.ndarray:
    """The registered ``vertices`` relaxed onto ``body`` with every edge pulled back to its length in
    ``source`` (the garment as modelled), outside the body, ``mirror`` partners kept each other's
    mirror image (:func:`mirror_partners` of ``source``; none when not given).

    Turning a sleeve down from a T-pose compresses the underarm and stretches the shoulder; the
    modelled lengths are the fabric's own, so the relaxation (:func:`tailor_warp.garments.relax.relax`)
    gives them back where the pose change took them away, and the drape does not start from a
    stretched or squashed rest.
    """
    from tailor_warp.garments.relax import body_collider, relax

    f = np.asarray(faces, dtype=np.int64)
    edges = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1), axis=0)
    rest = np.linalg.norm(source[edges[:, 0]] - source[edges[:, 1]], axis=1)
    mirror = np.full(len(vertices), -1, dtype=np.int32) if mirror is None else np.asarray(mirror, dtype=np.int32)
    return relax(symmetrized(vertices, mirror), edges, rest, mirror, f, body_collider(body, device))


def uv_charts(uv_faces: np.ndarray, count: int) -> np.ndarray:
    """(F,) the connected UV chart of each face (faces sharing a uv point are in one chart)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = np.concatenate([uv_faces[:, [0, 1]], uv_faces[:, [1, 2]]])
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(count, count))
    _, label = connected_components(graph, directed=False)
    _, chart = np.unique(label[uv_faces[:, 0]], return_inverse=True)
    return chart.ravel()


@dataclass
class SewingPattern:
    """UVs found to be a sewing pattern: ``uv_m`` the pattern in meters, ``panel_of_face`` each
    face's UV chart, ``meters_per_uv`` the unit, ``spread`` the largest per-chart ratio spread."""

    uv_m: np.ndarray
    panel_of_face: np.ndarray
    panels: list[str]
    meters_per_uv: float
    spread: float


def sewing_pattern(vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, uv_faces: np.ndarray,
                   meters_per_unit: float = 1.0) -> SewingPattern | None:
    """The UVs as a metric sewing pattern, or None when they are not one.

    A pattern-based tool writes each panel's flat coordinates as its UVs, so every edge's 3D length
    over its UV length is one number (the unit; a draped panel stretches a little) on every chart;
    a normalized unwrap (a [0, 1] atlas) gives a different ratio per chart. The middle 80 % of each
    chart's ratios must lie within ``PATTERN_SPREAD`` of its median, the charts' medians within it
    of each other, and the ratio must be a metric unit (m, cm, mm) within 10 %.
    """
    uv = np.asarray(uv, dtype=np.float64)
    chart = uv_charts(np.asarray(uv_faces), len(uv))
    edges3 = np.concatenate([vertices[faces[:, k]] - vertices[faces[:, (k + 1) % 3]] for k in range(3)])
    edges2 = np.concatenate([uv[uv_faces[:, k]] - uv[uv_faces[:, (k + 1) % 3]] for k in range(3)])
    length2 = np.linalg.norm(edges2, axis=1)
    ratio = np.linalg.norm(edges3, axis=1) * meters_per_unit / np.maximum(length2, 1e-30)
    edge_chart = np.tile(chart, 3)
    medians, spreads = [], []
    for c in range(int(chart.max()) + 1):
        r = ratio[(edge_chart == c) & (length2 > 0)]
        if len(r) < 3:
            return None
        median = float(np.median(r))
        lo, hi = np.percentile(r, [10, 90])
        medians.append(median)
        spreads.append(float(max(hi / median - 1.0, 1.0 - lo / median)))
    scale = float(np.median(medians))
    spread = max(max(spreads), float(np.max(np.abs(np.array(medians) / scale - 1.0))))
    unit = min(PATTERN_UNITS.values(), key=lambda u: abs(np.log(scale / u)))
    if spread > PATTERN_SPREAD or abs(np.log(scale / unit)) > np.log(1.1):
        return None
    return SewingPattern(_seen_from_outside(uv * unit, np.asarray(uv_faces), chart), chart.astype(np.int32),
                         [f"panel_{c}" for c in range(int(chart.max()) + 1)], unit, spread)


def _seen_from_outside(uv_m: np.ndarray, uv_faces: np.ndarray, chart: np.ndarray) -> np.ndarray:
    """The pattern with every panel laid as seen from the garment's outside: its triangles wound
    counter-clockwise, like the faces they flatten. A tool whose texture v runs downwards (glTF)
    hands each panel over mirrored, and Style3D drops triangles whose rest area is negative."""
    a, b, c = (uv_m[uv_faces[:, k]] for k in range(3))
    signed = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    out = uv_m.copy()
    for panel in range(int(chart.max()) + 1):
        mine = chart == panel
        if signed[mine].sum() < 0:
            out[np.unique(uv_faces[mine]), 0] *= -1.0  # uv points belong to one chart each
    return out
