"""The built-in garment designs: half patterns graded by the body's sizes and design parameters.

Three families share their pieces: *tops* (a bodice front and back, optional sleeves, a length
that runs from the hip down to the floor, so dresses are long tops), *trousers* (a front and a
back panel per leg, joined at the crotch) and *skirts* (a front and a back panel flaring from the
waist, or a straight skirt in gores). A jumpsuit is a sleeveless top sewn to trousers at the waist.

Every design parameter has a default in ``templates/manifest.json``; numbers are meters unless
named otherwise. Lengths are named levels of the body (``hip``, ``knee``, ``ankle``...) so one
design fits every body; ``length_offset`` moves the hem from there (positive is longer).
"""

from __future__ import annotations

import math

import numpy as np

from tailor_warp import words
from tailor_warp.errors import InvalidParameterError, check_range, unknown_name_error
from tailor_warp.garments.pattern import Dart, Edge, Panel, Pattern, Placement, Seam, curve, line
from tailor_warp.garments.placement import shoulder_excess, shoulder_line
from tailor_warp.garments.sizing import Sizes
from tailor_warp.waistband import WAISTBAND_EASE

# princess seams: at this share of a half bodice panel's width from the centre below the waist (where
# they meet the armhole is the design's ``princess_armhole``)
PRINCESS_SHARE = 0.5
# an elbow seam leaves the forearm piece at least this long [m] where it is shortest
ELBOW_SEAM_CLEARANCE = 0.04
CONE_FLARE = 1.25  # skirts flared at least this much are cut as cones
MAX_SPREAD = 0.95  # of a full circle: the most an annulus skirt's panels, laid side by side, may take
# a cone skirt spreading more than this (radius per meter of slant) hangs in flutes from a cone of this
# spread, which clears the hips, rather than standing out as a lampshade: soft fabric on a steep cone
# cannot buckle into folds at a cloth mesh's resolution, so the folds are placed and the drape finishes them
HANG_SPREAD = 0.3
FLUTE_WIDTH = 0.16  # m of the mean hem circumference per flute
# the least crotch extension of a trouser front and back panel, where the seat alone is as wide as the thigh
MIN_CROTCH_EXTENSION = {"front": 0.03, "back": 0.05}


def hem_height(sizes: Sizes, level: str, offset: float) -> float:
    """The hem's height above the floor: the length word ``level`` (:mod:`~tailor_warp.words`)
    moved ``offset`` lower (longer)."""
    return max(words.hem_height(_heights(sizes), level) - offset, words.FLOOR_CLEARANCE)


def _heights(sizes: Sizes) -> dict[str, float]:
    """The body's heights as :mod:`~tailor_warp.words` names them."""
    h = sizes.heights
    return {"ankle_height": h["ankle"], "knee_height": h["knee"], "crotch_height": h["crotch"], "hip_height": h["hip"],
            "waist_height": h["waist"], "bust_height": h["chest"]}


def _flip(edges: list[Edge]) -> list[Edge]:
    """The mirror image u -> -u of a counter-clockwise outline, still counter-clockwise."""
    return [Edge(e.name, e.controls[::-1] * [-1.0, 1.0]) for e in reversed(edges)]


def _torso_girths(sizes: Sizes, ease: float, waist_shaping: float, hem_y: float, hem_girth: float):
    """(levels, girths) of a top's ring: chest girth above the armpits, the body's shape below."""
    h, g = sizes.heights, sizes.girths
    chest = g["chest"] + ease
    waist = max(g["waist"] + ease, chest - waist_shaping * (chest - g["waist"] - ease * 0.5))
    hip = max(g["hip"] + ease, waist)
    levels = [h["chest"], h["waist"], h["hip"]]
    girths = [chest, waist, hip]
    if hem_y < h["hip"]:
        levels.append(hem_y)
        girths.append(hem_girth)
    order = np.argsort(levels)
    return np.asarray(levels, dtype=float)[order], np.asarray(girths, dtype=float)[order]


def top(sizes: Sizes, name: str, category: str, design: dict, hem_y: float | None = None) -> Pattern:
    """A bodice front and back cut on the fold, with optional set-in sleeves.

    With ``princess`` a bodice reaching below the waist is cut in centre and side panels
    (:func:`_princess_bodice`; a shorter one, a cropped tank top, is cut without), the sleeve's cap
    cut to match (:func:`_cap_to_armholes`); with ``elbow_seam`` a sleeve past the elbow is cut there
    (:func:`_sleeve`). ``hem_y`` overrides the design's length (a jumpsuit's bodice ends at its waist
    seam).
    """
    h = sizes.heights
    ease = design["ease"]
    if hem_y is None:
        hem_y = hem_height(sizes, design["length"], design["length_offset"])
        if hem_y > h["armpit"] - 0.08:
            raise InvalidParameterError(f"{name} length {design['length']!r} is too short for a top: expected 'cropped' or longer")
    hip_g = sizes.girths["hip"] + ease
    hem_g = hip_g * max(1.0, design["flare"])
    levels, girths = _torso_girths(sizes, ease, design["waist_shaping"], hem_y, hem_g)
    ring = lambda y: float(np.interp(y, levels, girths)) / 4.0  # a half panel is a quarter ring

    # the shoulder seam as placed on the body, plus the length the panels need over the shoulders
    lift = shoulder_excess(sizes)
    sx = sizes.shoulder_point[0]
    nx = sizes.neck_point[0] + design["neck_width"]
    if design["strap_width"] > 0:  # sleeveless: the shoulder narrows to a strap
        sx = min(sx, nx + design["strap_width"])
    sleeve = words.canonical("sleeve", design["sleeve"])
    bicep = sizes.girths["bicep"] + design["sleeve_ease"]
    # with a sleeve, the armhole must be long enough to take the sleeve's width
    depth = max(0.10, 0.55 * bicep) if sleeve != "sleeveless" else design["armhole_depth"]
    shoulder_y = float(shoulder_line(sizes, np.array([sx]))[0]) + lift
    ny = float(shoulder_line(sizes, np.array([nx]))[0]) + lift
    pit_y = shoulder_y - lift - depth
    pit_w = ring(pit_y)
    waist_y = h["waist"]

    def half(neck_depth: float, back: bool) -> list[Edge]:
        w_hem = ring(hem_y)
        edges = [line("hem", (0.0, hem_y), (w_hem, hem_y))]
        if hem_y < waist_y - 0.05:
            edges.append(curve("side_lower", (w_hem, hem_y), (ring(h["hip"]), min(h["hip"], 0.5 * (hem_y + waist_y))), (ring(waist_y), waist_y)))
            mid = 0.5 * (waist_y + pit_y)
            edges.append(curve("side_upper", (ring(waist_y), waist_y), (ring(mid), mid), (pit_w, pit_y)))
        else:
            edges.append(line("side_upper", (w_hem, hem_y), (pit_w, pit_y)))
        edges.append(curve("armhole", (pit_w, pit_y), (sx - 0.01, pit_y + 0.35 * depth), (sx, shoulder_y - 0.03), (sx, shoulder_y)))
        neck_y = ny
        edges.append(line("shoulder", (sx, shoulder_y), (nx, neck_y)))
        edges.append(curve("neck", (nx, neck_y), (nx, neck_y - neck_depth), (0.0, neck_y - neck_depth)))
        edges.append(line("fold", (0.0, neck_y - neck_depth), (0.0, hem_y)))
        return _flip(edges) if back else edges

    front_edges = half(_pattern_neck_depth(sizes, design["neckline"], design["neck_width"]), back=False)
    back_edges = half(design["back_neckline"], back=True)
    # princess seams follow the side seam's curve below the waist: a top ending above it is cut without them
    if design.get("princess", 0.0) and hem_y < waist_y - 0.05:
        panels, seams, boundaries = _princess_bodice(front_edges, back_edges, levels, girths, waist_y, design["princess_armhole"])
    else:
        front = Panel("front", front_edges, Placement("torso", "center", 0.0, levels=levels, girths=girths), fold="fold")
        back = Panel("back", back_edges, Placement("torso", "center", 0.5, levels=levels, girths=girths), fold="fold")
        panels = [front, back]
        sides = [e.name for e in front.edges if e.name.startswith("side")]
        seams = [Seam(("front", s), ("back", s)) for s in sides] + [Seam(("front", "shoulder"), ("back", "shoulder"))]
        boundaries = {(p.name, e): e for p in panels for e in ("hem", "neck", "armhole")}
    if sleeve != "sleeveless":
        # the armhole, in one piece or two (princess seams), takes the sleeve's cap
        armholes = {key: edge for key, edge in boundaries.items() if edge == "armhole"}
        boundaries = {key: edge for key, edge in boundaries.items() if edge != "armhole"}
        named = {p.name: p for p in panels}
        hole = {side: sum(named[n].edge(e).length() for n, e in armholes if n.startswith(side)) for side in ("front", "back")}
        sleeves = _sleeve(sizes, hole["front"], hole["back"], bicep, sleeve, design)
        cap, cap_seams = _cap_to_armholes(sleeves[0], panels)
        panels += [cap, *sleeves[1:]]
        seams += cap_seams + [Seam((p.name, "underarm_front"), (p.name, "underarm_back")) for p in sleeves]
        seams += [Seam(("sleeve", e), ("forearm", e)) for e in ("elbow_front", "elbow_back") if len(sleeves) > 1]
        boundaries[(sleeves[-1].name, "cuff")] = "cuff"
    return Pattern(name, category, panels, seams, boundaries, dict(design))


def _split(edge: Edge, t: float, first: str, second: str) -> tuple[Edge, Edge]:
    """A cubic Bézier ``edge`` cut at parameter ``t`` into its two pieces (de Casteljau)."""
    a, b, c, d = edge.controls
    ab, bc, cd = a + t * (b - a), b + t * (c - b), c + t * (d - c)
    abc, bcd = ab + t * (bc - ab), bc + t * (cd - bc)
    at = abc + t * (bcd - abc)
    return curve(first, a, ab, abc, at), curve(second, at, bcd, cd, d)


def _princess_bodice(front_edges: list[Edge], back_edges: list[Edge], levels: np.ndarray, girths: np.ndarray,
                     waist_y: float, armhole_t: float) -> tuple[list[Panel], list[Seam], dict]:
    """A bodice with princess seams: each half panel cut, from the hem up into its armhole,
    into a centre panel on the fold and a one-sided side panel.

    The side seams' bands of shear (a flat panel wrapping the waist-to-hip and bust-to-waist double
    curvature across a quarter of the body) are split between two narrower panels, as the pencil
    skirt's gores split them. Below the waist the seam is the side seam's curve at
    :data:`PRINCESS_SHARE` of its distance from the fold, so each panel keeps its share of the width at
    every level (the hips' included); above, it curves into the armhole, meeting it at parameter
    ``armhole_t`` of the armhole's curve from the underarm: higher, the centre panel narrows over the
    upper chest, where a heavy top's weight shears it. Both panels take the same curve, so its two
    sides have one length.
    """
    def cut(edges: list[Edge], back: bool) -> tuple[list[Edge], list[Edge]]:
        edges = _flip(edges) if back else edges  # drawn as a front, flipped back at the end
        named = {e.name: e for e in edges}
        lower, upper = _split(named["armhole"], armhole_t, "armhole_lower", "armhole")
        meet = lower.end
        hem = named["hem"]
        seam_lower = Edge("princess_lower", named["side_lower"].controls * [PRINCESS_SHARE, 1.0])
        (u_hem, hem_y), (u_waist, _) = seam_lower.start, seam_lower.end
        seam_upper = curve("princess_upper", (u_waist, waist_y), (u_waist, 0.5 * (waist_y + meet[1])), meet)
        centre = [line("hem", hem.start, (u_hem, hem_y)), seam_lower, seam_upper, upper]
        centre += [e for e in edges if e.name in ("shoulder", "neck", "fold")]
        side = [line("hem", (u_hem, hem_y), hem.end)] + [e for e in edges if e.name.startswith("side")] + [lower]
        side += [Edge("princess_upper", seam_upper.controls[::-1]), Edge("princess_lower", seam_lower.controls[::-1])]
        return (_flip(centre), _flip(side)) if back else (centre, side)

    panels, seams = [], []
    for name, edges, turn in (("front", front_edges, 0.0), ("back", back_edges, 0.5)):
        centre, side = cut(edges, back=turn > 0)
        placement = Placement("torso", "center", turn, levels=levels, girths=girths)
        panels += [Panel(name, centre, placement, fold="fold"), Panel(f"{name}_side", side, placement)]
        seams += [Seam((name, s), (f"{name}_side", s)) for s in ("princess_lower", "princess_upper")]
    seams += [Seam(("front_side", e.name), ("back_side", e.name)) for e in panels[1].edges if e.name.startswith("side")]
    seams.append(Seam(("front", "shoulder"), ("back", "shoulder")))
    boundaries = {}
    for panel in panels:
        for e in panel.edges:
            if e.name in ("hem", "neck") or e.name.startswith("armhole"):
                boundaries[(panel.name, e.name)] = e.name.split("_")[0]
    return panels, seams, boundaries


def _split_at_length(edge: Edge, length: float, first: str, second: str) -> tuple[Edge, Edge]:
    """``edge`` cut where ``length`` [m] of it has been walked (bisection on :func:`_split`'s parameter)."""
    lo, hi = 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _split(edge, mid, first, second)[0].length() < length else (lo, mid)
    return _split(edge, 0.5 * (lo + hi), first, second)


def _cap_to_armholes(sleeve: Panel, bodice: list[Panel]) -> tuple[Panel, list[Seam]]:
    """The sleeve with its cap halves cut to the armhole pieces of ``bodice`` they are sewn to, and those seams.

    A bodice with princess seams has each armhole in two, the side panel's ``armhole_lower`` from the
    underarm and the centre panel's ``armhole`` above it; the cap half is cut where it has run the lower
    piece's length from the underarm, so every piece of the cap is as long as the armhole piece it takes.
    """
    named = {p.name: p for p in bodice}
    edges, seams = [], []
    for e in sleeve.edges:
        if e.name not in ("cap_front", "cap_back"):
            edges.append(e)
            continue
        side = e.name.removeprefix("cap_")
        if f"{side}_side" not in named:  # no princess seams: the cap half takes the whole armhole half
            edges.append(e)
            seams.append(Seam(("sleeve", e.name), (side, "armhole")))
            continue
        lower = named[f"{side}_side"].edge("armhole_lower").length()
        # cap_back runs from the underarm up to the crown, cap_front from the crown down to the underarm
        if side == "back":
            pieces = _split_at_length(e, lower, f"{e.name}_lower", e.name)
        else:
            pieces = _split_at_length(e, e.length() - lower, e.name, f"{e.name}_lower")
        edges += pieces
        seams += [Seam(("sleeve", f"{e.name}_lower"), (f"{side}_side", "armhole_lower")), Seam(("sleeve", e.name), (side, "armhole"))]
    return Panel(sleeve.name, edges, sleeve.placement, sleeve.fold), seams


def _arm_length(sizes: Sizes, sleeve: str) -> float:
    """How far down the arm axis (from the shoulder joint, over the elbow) the cuff of ``sleeve`` sits.

    The word's arc length runs from the top of the shoulder (:mod:`~tailor_warp.words`);
    on the upper arm it is the projection onto the shoulder-top-to-elbow bone, beyond the elbow
    both run down the same forearm.
    """
    joint, elbow, wrist = sizes.arm_axis
    top = sizes.shoulder_top
    upper, fore = float(np.linalg.norm(elbow - top)), float(np.linalg.norm(wrist - elbow))
    arc = float(words.sleeve_end(upper, fore, sleeve))
    if arc >= upper:
        return float(np.linalg.norm(elbow - joint)) + arc - upper
    bone = (elbow - top) / upper
    axis = (elbow - joint) / np.linalg.norm(elbow - joint)
    return (arc - float((joint - top) @ bone)) / float(axis @ bone)


def _cap_edge(name: str, half_width: float, height: float, sign: float) -> Edge:
    """One half of a sleeve cap, from the underarm (sign * half_width, 0) up to its crown (0, height)."""
    return curve(name, (sign * half_width, 0.0), (sign * half_width * 0.55, 0.15 * height), (sign * half_width * 0.35, height), (0.0, height))


def _sleeve(sizes: Sizes, front_hole: float, back_hole: float, bicep: float, sleeve: str, design: dict) -> list[Panel]:
    """A set-in sleeve for the left arm: a cap whose two halves match the armhole, tapering to the cuff.

    The panel's centre line runs along the top of the arm; seen from outside, the back of the arm
    is at +u. The cap height is solved (bisection) so a cap half is as long as its armhole half.
    A sleeve reaching past the elbow is cut there in two when the design's ``elbow_seam`` is on:
    an upper piece and a forearm piece, along the mitre of :func:`_elbow_reach` (:func:`_elbow_curve`).
    """
    half_w = 0.5 * bicep
    shoulder, elbow, _ = sizes.arm_axis
    tip = np.array([sizes.shoulder_point[0], sizes.shoulder_point[1], shoulder[2]])
    axis = (shoulder - elbow) / np.linalg.norm(shoulder - elbow)
    crown_level = float((tip - shoulder) @ axis)  # arm level of the shoulder tip, past the joint
    target = 0.5 * (front_hole + back_hole)
    lo, hi = 0.0, 0.6
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _cap_edge("c", half_w, mid, 1.0).length() < target else (lo, mid)
    cap_h = max(0.03, 0.5 * (lo + hi))
    base = crown_level - cap_h
    cuff_level = min(-_arm_length(sizes, sleeve), base - 0.04)
    full = _arm_length(sizes, "long")
    taper = min(1.0, -cuff_level / full)
    cuff_girth = max(bicep + taper * (sizes.girths["wrist"] - sizes.girths["bicep"]), sizes.girths["wrist"] + design["sleeve_ease"] + 0.04)
    hw = 0.5 * cuff_girth
    v_cuff = cuff_level - base
    levels = np.array([cuff_level, base, crown_level + 0.1])
    girths = np.array([cuff_girth, bicep, bicep])
    cap = [_cap_edge("cap_back", half_w, cap_h, 1.0), Edge("cap_front", _cap_edge("c", half_w, cap_h, -1.0).controls[::-1])]
    back, front = line("underarm_back", (hw, v_cuff), (half_w, 0.0)), line("underarm_front", (-half_w, 0.0), (-hw, v_cuff))
    elbow_level = -float(np.linalg.norm(elbow - shoulder))
    v_elbow = elbow_level - base
    reach = _elbow_reach(sizes, float(np.interp(elbow_level, levels, girths)))
    if not design.get("elbow_seam", 0.0) or v_elbow - reach < v_cuff + ELBOW_SEAM_CLEARANCE:
        edges = [line("cuff", (-hw, v_cuff), (hw, v_cuff)), back, *cap, front]
        return [Panel("sleeve", edges, Placement("arm", "center", 0.25, v0=base, levels=levels, girths=girths))]
    u_elbow = float(np.interp(v_elbow, [v_cuff, 0.0], [hw, half_w]))  # the underarm lines' half width at the elbow
    back_lower, back_upper = line("underarm_back", back.start, (u_elbow, v_elbow)), line("underarm_back", (u_elbow, v_elbow), back.end)
    front_upper, front_lower = line("underarm_front", front.start, (-u_elbow, v_elbow)), line("underarm_front", (-u_elbow, v_elbow), front.end)
    # both pieces reach past the elbow's level at the back of the arm (the bend's outside, the longer way round) and
    # stop short of it at the front: each is cut along the mitre on its own bone
    upper_edges = [*_elbow_curve(u_elbow, v_elbow, reach), back_upper, *cap, front_upper]
    lower_edges = [line("cuff", (-hw, v_cuff), (hw, v_cuff)), back_lower, *_reversed(_elbow_curve(u_elbow, v_elbow, -reach)), front_lower]
    place = lambda bone: Placement("arm", "center", 0.25, v0=base, levels=levels, girths=girths, bone=bone)
    return [Panel("sleeve", upper_edges, place("upper")), Panel("forearm", lower_edges, place("lower"))]


def _reversed(edges: list[Edge]) -> list[Edge]:
    """A chain of edges walked the other way."""
    return [Edge(e.name, e.controls[::-1]) for e in reversed(edges)]


def _elbow_reach(sizes: Sizes, girth: float) -> float:
    """How far a mitred elbow seam reaches above and below the elbow's level on a sleeve of ``girth`` there.

    Two straight tubes of radius r meeting at the plane that halves their bend angle b meet along
    a curve that lies r tan(b / 2) cos(phi) past the elbow at angle phi from the bend's outside: each
    tube develops into a flat piece, so a sleeve cut along that curve follows a bent arm without the
    shear a straight one-piece sleeve takes there. The bend counts as far as it turns the forearm
    toward the front of the body (the seam's curve puts the outside at the back of the arm).
    """
    shoulder, elbow, wrist = sizes.arm_axis
    upper = (elbow - shoulder) / np.linalg.norm(elbow - shoulder)
    fore = (wrist - elbow) / np.linalg.norm(wrist - elbow)
    turn = fore - upper
    bend = 2.0 * np.arcsin(min(1.0, 0.5 * float(np.linalg.norm(turn))))
    toward_front = max(0.0, float(turn[2])) / max(float(np.linalg.norm(turn)), 1e-9)
    return girth / (2.0 * np.pi) * np.tan(0.5 * bend) * toward_front


def _elbow_curve(u_elbow: float, v_elbow: float, reach: float) -> list[Edge]:
    """The elbow seam across a sleeve ``2 u_elbow`` wide, from u = -u_elbow to +u_elbow: one period of
    ``v_elbow - reach sin(pi u / u_elbow)`` (the front of the arm, at -u, ``reach`` above the elbow at
    its middle), each half period a cubic through the sine's ends and peak with its slope at the ends."""
    handle, rise = 4.0 / (3.0 * np.pi) * u_elbow, 4.0 / 3.0 * reach

    def half(name: str, u0: float, u1: float, height: float) -> Edge:
        step = handle if u1 > u0 else -handle
        return curve(name, (u0, v_elbow), (u0 + step, v_elbow + height), (u1 - step, v_elbow + height), (u1, v_elbow))

    return [half("elbow_front", -u_elbow, 0.0, rise), half("elbow_back", 0.0, u_elbow, -rise)]


def trousers(sizes: Sizes, name: str, category: str, design: dict, waist_y: float | None = None,
             waist_girth: float | None = None) -> Pattern:
    """A front and a back panel for the left leg, joined to the right leg along the centre lines and crotch curves.

    Panel u = 0 is the leg's crease; the front's outer side is at +u. The back takes the larger
    share of the seat and thigh, as trousers are cut. ``waist_y`` and ``waist_girth`` place and size
    a waist that is sewn to a bodice (a jumpsuit's) instead of finished with a waistband.
    ``back_darts`` (m) is the depth of a dart from the middle of each back panel's waistband (none
    under a bodice): without one, the back cannot take a full seat's curve below a waistband held
    at the waist and shears across it.
    """
    h, g = sizes.heights, sizes.girths
    ease = design["ease"]
    top_y = waist_y if waist_y is not None else h["waist"] - design["rise_drop"]
    hem_y = hem_height(sizes, design["length"], design["length_offset"])
    crotch_y = h["crotch"] - design["crotch_drop"]
    if hem_y > crotch_y - 0.04:
        raise InvalidParameterError(f"{name} length {design['length']!r} is above the crotch: expected 'thigh' or longer")
    hip_y = min(h["hip"], top_y - 0.04)
    waist = waist_girth if waist_girth is not None else float(np.interp(top_y, sizes.torso_levels, sizes.torso_girth)) + WAISTBAND_EASE
    seat = max(g["hip"] + ease, waist)
    shares = {"front": 0.45, "back": 0.55}
    # each panel covers its share of half the seat above the crotch; below it the leg takes its share
    # of the thigh, and the crotch extension makes up what the seat's share lacks of the thigh's
    extension = {k: max(share * (g["thigh"] + ease - 0.5 * seat), MIN_CROTCH_EXTENSION[k]) for k, share in shares.items()}
    leg_width = {k: 0.5 * share * seat + extension[k] for k, share in shares.items()}
    thigh = sum(leg_width.values())
    knee_y, ankle_y = h["knee"], h["ankle"]
    leg_levels = np.array([ankle_y, knee_y, crotch_y - 0.03, crotch_y + 0.1])
    leg_girths = np.array([g["ankle"] + ease + 0.10, g["knee"] + ease + 0.05, thigh, thigh])
    hem = max(float(np.interp(hem_y, leg_levels, leg_girths)) * design["flare"], g["ankle"] + 0.1)
    above_hem = leg_levels > hem_y  # the leg's ring starts at the hem
    leg_levels = np.concatenate([[hem_y], leg_levels[above_hem]])
    leg_girths = np.concatenate([[hem], leg_girths[above_hem]])

    def half(panel: str) -> list[Edge]:
        v = lambda y: y - top_y  # panel v is height below the waist seam
        share, ext = shares[panel], extension[panel]
        w_leg, w_hem = leg_width[panel], share * hem
        # u = 0 is the leg's crease: the leg spans +-w_leg / 2 at the crotch, the centre front (back)
        # line, sewn to the other leg's, stands ext in from its inner edge; the side rises from the
        # hem to the crotch, straight up to the seat (the panel is its share of the seat wide there),
        # then curves in to the waist
        inner, cx, outer = ext - 0.5 * w_leg, -0.5 * w_leg, 0.5 * w_leg
        outer_top = inner + 0.25 * waist  # the waist splits evenly, as a bodice's hem does
        return [
            line("hem", (-0.5 * w_hem, v(hem_y)), (0.5 * w_hem, v(hem_y))),
            curve("outseam", (0.5 * w_hem, v(hem_y)), (outer, v(crotch_y + 0.4 * (hem_y - crotch_y))), (outer, v(crotch_y))),
            line("seat", (outer, v(crotch_y)), (outer, v(hip_y))),
            curve("hip", (outer, v(hip_y)), (outer, 0.5 * v(hip_y)), (outer_top, 0.0)),
            line("waist", (outer_top, 0.0), (inner, 0.0)),
            # the centre line runs straight down to the seat, then the crotch scoops out to the inseam
            line("centre", (inner, 0.0), (inner, v(hip_y))),
            curve("crotch", (inner, v(hip_y)), (inner, v(crotch_y)), (cx, v(crotch_y))),
            # the inseam leaves the crotch point curving down: its control lies 40 % of the way to the hem
            curve("inseam", (cx, v(crotch_y)), (-0.5 * w_leg, v(crotch_y + 0.4 * (hem_y - crotch_y))), (-0.5 * w_hem, v(hem_y))),
        ]

    front_share = shares["front"]
    hip_levels = np.array([crotch_y, hip_y, top_y])
    hip_girths = np.array([seat, seat, waist])
    common = {"part": "leg", "anchor": "span", "v0": top_y, "levels": leg_levels, "girths": leg_girths,
              "hip_blend": (crotch_y - 0.02, hip_y), "hip_levels": hip_levels, "hip_girths": hip_girths}
    front = Panel("front_leg", half("front"),
                  Placement(turn=-0.5 * front_share, turn_end=0.5 * front_share, hip_turns=(0.0, 0.25), **common))
    back = Panel("back_leg", _flip(half("back")),
                 Placement(turn=0.5 * front_share, turn_end=1.0 - 0.5 * front_share, hip_turns=(0.25, 0.5), **common))
    seams = [Seam(("front_leg", side), ("back_leg", side)) for side in ("outseam", "seat", "hip")]
    seams += [Seam(("front_leg", "inseam"), ("back_leg", "inseam")),
              *(Seam((panel, edge), (panel, edge)) for panel in ("front_leg", "back_leg") for edge in ("centre", "crotch"))]
    boundaries = {("front_leg", "hem"): "hem", ("back_leg", "hem"): "hem",
                  ("front_leg", "waist"): "waist", ("back_leg", "waist"): "waist"}
    # a back dart halfway along each back waist, ending short of the seat's fullest line
    depth = min(design.get("back_darts", 0.0), 0.8 * (top_y - hip_y))
    darts = [Dart("back_leg", "waist", 0.5, depth)] if depth > 0.0 and waist_y is None else []
    return Pattern(name, category, [front, back], seams, boundaries, dict(design), darts)


def skirt(sizes: Sizes, name: str, category: str, design: dict) -> Pattern:
    """A skirt from the waist to the hem, flared by ``flare``.

    A flared skirt (``flare`` from ``CONE_FLARE``) is cut as pieces of an annulus, which hang as a
    cone from the waist: a front and a back panel cut on the fold. A straighter one follows the
    hips and narrows or widens to the hem, cut in ``gores`` (a design parameter, default 2: a front
    and a back) equal panels around the body (:func:`_gored_skirt`).
    """
    h, g = sizes.heights, sizes.girths
    ease = design["ease"]
    top_y = h["waist"] - design["rise_drop"]
    hem_y = hem_height(sizes, design["length"], design["length_offset"])
    if hem_y > h["hip"] - 0.05:
        raise InvalidParameterError(f"{name} length {design['length']!r} is too short for a skirt: expected 'crotch' or longer")
    waist = float(np.interp(top_y, sizes.torso_levels, sizes.torso_girth)) + WAISTBAND_EASE
    hip_y = min(h["hip"], top_y - 0.06)
    hip = max(g["hip"] + ease, waist)
    if design["flare"] >= CONE_FLARE:
        return _flared_skirt(name, category, design, top_y, hem_y, hip_y, waist, hip)
    # a narrow hem still has to pass around both legs
    hem = max(hip * design["flare"], 2.0 * g["knee"] + 0.12)
    gores = design.get("gores", 2.0)
    if gores != int(gores) or int(gores) % 2:
        raise InvalidParameterError(f"design parameter {name}.gores={gores!r} is not an even whole number: expected 2 (a front and "
                                    "a back), 4, 6, 8 ... panels around the body")
    return _gored_skirt(name, category, design, int(gores), np.array([hem_y, hip_y, top_y]), np.array([hem, hip, waist]))


def _gored_skirt(name: str, category: str, design: dict, gores: int, levels: np.ndarray, girths: np.ndarray) -> Pattern:
    """``gores`` equal panels around the body, one centred at the front and one at the back (those two
    cut on the fold), the others one-sided and mirrored: seams at turns (k + 1/2) / gores.

    A doubly curved body (the hips' curve under the waist, the seat) can only be covered by a flat
    panel that shears; the shear grows with the panel's width, so more gores leave the fabric less
    of it to take (``benchmarks/results/cpu-2026-12-25/gores.py``). Each panel is as wide at every
    level as its share of the girth there, symmetric about its grain line, so both sides of every
    seam have one shape and one length.
    """
    hem_y, hip_y, top_y = levels
    hem, hip, waist = girths

    def seam(edge_name: str, share: float) -> Edge:
        """A panel's side ``share`` of the girth from its grain line (negative: its left side), hem to waist."""
        w_hem, w_hip, w_top = hem * share, hip * share, waist * share
        # the hem is cut straight (not raised at the sides as a flared skirt usually is) because
        # the panel is spread over its ring level by level; relaxing evens it out
        return curve(edge_name, (w_hem, hem_y), (w_hip + 0.3 * (w_hem - w_hip), hip_y - 0.05), (w_hip, hip_y), (w_top, top_y))

    half = 0.5 / gores  # a seam's share of the girth from the grain line of the panels it joins
    common = {"part": "torso", "anchor": "span", "levels": levels, "girths": girths}
    front_edges = [line("hem", (0.0, hem_y), (hem * half, hem_y)), seam("side", half),
                   line("waist", (waist * half, top_y), (0.0, top_y)), line("fold", (0.0, top_y), (0.0, hem_y))]
    panels = [Panel("front", front_edges, Placement(turn=0.0, turn_end=half, **common), fold="fold")]
    for k in range(1, gores // 2):
        right = seam("back_seam", half)
        left = Edge("front_seam", seam("front_seam", -half).controls[::-1])  # drawn down, the outline's way
        edges = [line("hem", left.end, right.start), right, line("waist", right.end, left.start), left]
        panels.append(Panel(f"gore{k}", edges, Placement(turn=(k - 0.5) / gores, turn_end=(k + 0.5) / gores, **common)))
    panels.append(Panel("back", _flip(front_edges), Placement(turn=0.5 - half, turn_end=0.5, **common), fold="fold"))
    sides = [("front", "side")] + [(f"gore{k}", edge) for k in range(1, gores // 2) for edge in ("front_seam", "back_seam")] + [("back", "side")]
    seams = [Seam(a, b) for a, b in zip(sides[::2], sides[1::2])]
    boundaries = {(panel.name, edge): edge for panel in panels for edge in ("hem", "waist")}
    return Pattern(name, category, panels, seams, boundaries, dict(design))


def _arc(name: str, rho: float, a0: float, a1: float, apex: float) -> Edge:
    """A circular arc of radius ``rho`` around (0, ``apex``) from angle ``a0`` to ``a1`` (0 is straight
    down, positive toward +u), as a cubic Bézier (within 0.03 % of the circle for a quarter turn)."""
    point = lambda a: np.array([rho * np.sin(a), apex - rho * np.cos(a)])
    tangent = lambda a: np.array([np.cos(a), np.sin(a)])
    handle = 4.0 / 3.0 * np.tan((a1 - a0) / 4.0) * rho
    return curve(name, point(a0), point(a0) + handle * tangent(a0), point(a1) - handle * tangent(a1), point(a1))


def _flared_skirt(name: str, category: str, design: dict, top_y: float, hem_y: float, hip_y: float, waist: float, hip: float) -> Pattern:
    """Quarter-annulus pieces of a cone from the waist, wide enough to clear the hips; one wider than
    :data:`HANG_SPREAD` is cut long enough to reach the hem hanging in flutes."""
    drop, hip_drop = top_y - hem_y, max(top_y - hip_y, 0.05)
    hem = max(hip * design["flare"], waist + (hip - waist) * drop / hip_drop)
    # slant length and spread of the cone whose vertical length is `drop`
    radial = (hem - waist) / (2.0 * np.pi)
    slant = float(np.hypot(drop, radial))
    hang, flutes = radial / slant, 0
    if hang > HANG_SPREAD:
        hang, slant = HANG_SPREAD, drop / np.sqrt(1.0 - HANG_SPREAD**2)
        flutes = max(4, round(2.0 * np.pi * (waist / (2.0 * np.pi) + hang * slant) / FLUTE_WIDTH))
    spread = min(radial / slant, MAX_SPREAD)
    angle = 2.0 * np.pi * spread / 4.0  # of a half panel, in the flat pattern
    rho_w = waist / (4.0 * angle)
    rho_h = rho_w + slant
    apex = top_y + rho_w
    edges = [
        _arc("hem", rho_h, 0.0, angle, apex),
        line("side", (rho_h * np.sin(angle), apex - rho_h * np.cos(angle)), (rho_w * np.sin(angle), apex - rho_w * np.cos(angle))),
        _arc("waist", rho_w, angle, 0.0, apex),
        line("fold", (0.0, top_y), (0.0, apex - rho_h)),
    ]
    common = {"part": "torso", "anchor": "cone", "apex": apex, "apex_height": top_y + rho_w * np.sqrt(1.0 - spread**2), "spread": spread,
              "hang": hang, "flutes": flutes, "top_rho": rho_w}
    front = Panel("front", edges, Placement(turn=0.0, **common), fold="fold")
    back = Panel("back", _flip(edges), Placement(turn=0.5, **common), fold="fold")
    seams = [Seam(("front", "side"), ("back", "side"))]
    boundaries = {("front", "hem"): "hem", ("back", "hem"): "hem", ("front", "waist"): "waist", ("back", "waist"): "waist"}
    return Pattern(name, category, [front, back], seams, boundaries, dict(design))


def jumpsuit(sizes: Sizes, name: str, category: str, design: dict) -> Pattern:
    """A top whose hem is sewn at the waist to trousers."""
    waist_y = sizes.heights["waist"] - design["rise_drop"]
    bodice = top(sizes, name, category, dict(design, flare=1.0), hem_y=waist_y)
    # the front and back are cut on the fold: their half hems go round the body twice
    hem_girth = 2.0 * sum(e.length() for p in bodice.panels if p.name in ("front", "back") for e in p.edges if e.name == "hem")
    legs = trousers(sizes, name, category, design, waist_y=waist_y, waist_girth=hem_girth)
    seams = bodice.seams + legs.seams + [Seam(("front", "hem"), ("front_leg", "waist")), Seam(("back", "hem"), ("back_leg", "waist"))]
    boundaries = {k: v for k, v in bodice.boundaries.items() if v != "hem"}
    boundaries.update({k: v for k, v in legs.boundaries.items() if v != "waist"})
    return Pattern(name, category, bodice.panels + legs.panels, seams, boundaries, dict(design))


FAMILIES = {"top": top, "trousers": trousers, "skirt": skirt, "jumpsuit": jumpsuit}


def checked_design(template: str, defaults: dict, design: dict | None) -> dict:
    """``defaults`` overridden by ``design``, with unknown names, words and out-of-range numbers rejected.

    ``length`` and ``sleeve`` are words; ``ease`` and ``flare`` may be words too
    (:mod:`~tailor_warp.words`) and become the pattern's numbers: the girth ease that
    stands the word's distance off the body, and the flare. A ``neckline`` word stays a word until
    the pattern is drawn on a body (:func:`top`).
    """
    merged = dict(defaults)
    for key, value in (design or {}).items():
        if key not in defaults:
            raise unknown_name_error(f"design parameter of {template}", key, defaults)
        merged[key] = value
    for key, value in merged.items():
        if key in ("length", "sleeve") or (key == "neckline" and isinstance(value, str)):
            merged[key] = words.canonical(key, value)
            continue
        if key == "ease" and words.is_word("ease", value):
            value = words.girth_ease(words.ease_distance(value))
        elif key == "flare" and words.is_word("flare", value):
            value = words.flare(value)
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"design parameter {template}.{key}={value!r} is not a number or a {key} word") from None
        low, high = RANGES.get(key, (-math.inf, math.inf))
        merged[key] = check_range(f"design parameter of {template}", key, number, low, high)
    return merged


def _pattern_neck_depth(sizes: Sizes, neckline: float | str, neck_width: float) -> float:
    """The front neck's drop on the pattern: ``neckline`` as a number, or for a word the drop that
    puts the neckline's centre the word's depth below the neck base.

    The pattern's neck point sits on the shoulder line (plus the panels' length over the shoulder
    dome, which the dome takes up before the front begins), so the drop is the depth plus the
    shoulder line's height over the neck base there.
    """
    if not isinstance(neckline, str):
        return float(neckline)
    nx = sizes.neck_point[0] + neck_width
    above = float(shoulder_line(sizes, np.array([nx]))[0]) - sizes.heights["neck"]
    low, high = RANGES["neckline"]
    return float(np.clip(words.neckline_depth(neckline) + above, low, high))


RANGES = {
    "gores": (2.0, 16.0), "princess": (0.0, 1.0), "princess_armhole": (0.2, 0.8), "elbow_seam": (0.0, 1.0), "ease": (-0.05, 0.6), "sleeve_ease": (0.0, 0.4), "flare": (0.6, 6.0), "neckline": (0.0, 0.35),
    "back_neckline": (0.0, 0.3), "neck_width": (-0.02, 0.12), "strap_width": (0.0, 0.15), "length_offset": (-0.4, 0.4),
    "waist_shaping": (0.0, 1.0), "armhole_depth": (0.1, 0.35), "rise_drop": (-0.05, 0.2), "crotch_drop": (0.0, 0.12),
    "back_darts": (0.0, 0.2),
}
