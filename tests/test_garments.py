"""Garment templates: meshing, the built garments' acceptance checks, posing, retargeting, USD.

Every built-in template is checked on the average body; the tshirt and trousers also on four
contrasting bodies (the full 12 x 5 matrix is ``test_every_template_on_every_body``, marked slow:
about 5 s per garment on one CPU core). Checks use independent code: numpy edge counting for
manifoldness, trimesh surface samples and the Warp winding-number distance for penetration,
libigl point-to-mesh distances for posing.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import igl
import numpy as np
import pytest

from tailor_warp.errors import InvalidParameterError
from tailor_warp.garments.mesher import triangulate_outline
from tailor_warp.spec import BodySpec

TARGET = 0.01
BODY_SPECS = {
    "average": BodySpec(),
    "tall_man": BodySpec(phenotypes={"gender": 0.0, "height": 0.85, "muscle": 0.7}),
    "heavy_woman": BodySpec(phenotypes={"gender": 1.0, "weight": 0.9}),
    "child": BodySpec(age_years=8),
    "slim_woman": BodySpec(phenotypes={"gender": 1.0, "weight": 0.1, "height": 0.3}),
}
TEMPLATES = ["tshirt", "longsleeve", "tanktop", "hoodie", "trousers", "shorts", "skirt_pencil", "skirt_aline",
             "skirt_circle", "dress_sheath", "dress_aline_maxi", "jumpsuit"]
LABELS = {
    "tshirt": {"neck", "hem", "cuff_left", "cuff_right"}, "longsleeve": {"neck", "hem", "cuff_left", "cuff_right"},
    "hoodie": {"neck", "hem", "cuff_left", "cuff_right"}, "tanktop": {"neck", "hem", "armhole"},
    "dress_sheath": {"neck", "hem", "armhole"}, "dress_aline_maxi": {"neck", "hem", "armhole"},
    "trousers": {"waist", "hem_left", "hem_right"}, "shorts": {"waist", "hem_left", "hem_right"},
    "skirt_pencil": {"waist", "hem"}, "skirt_aline": {"waist", "hem"}, "skirt_circle": {"waist", "hem"},
    "jumpsuit": {"neck", "cuff_left", "cuff_right", "hem_left", "hem_right"},
}


@pytest.fixture(scope="module")
def bodies():
    from tailor_warp.body import build_body

    return {name: build_body(spec) for name, spec in BODY_SPECS.items()}


@pytest.fixture(scope="module")
def built(bodies):
    """Garments built once per (template, body) and shared by the tests below."""
    from tailor_warp.garments import build_garment

    cache = {}

    def get(template: str, body: str = "average"):
        if (template, body) not in cache:
            cache[(template, body)] = build_garment(template, bodies[body])
        return cache[(template, body)]

    return get


# ----------------------------------------------------------------------------- 2D mesher

def _shoelace(p: np.ndarray) -> float:
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


@pytest.mark.parametrize("shape", ["disc", "concave"])
def test_mesher_fills_the_outline_with_well_shaped_triangles(shape):
    h = 0.01
    if shape == "disc":
        t = np.linspace(0, 2 * np.pi, int(2 * np.pi * 0.2 / h), endpoint=False)
        outline = np.stack([0.2 * np.cos(t), 0.2 * np.sin(t)], axis=1)
    else:  # an L: a reflex corner the Delaunay triangulation must not cut across
        corners = np.array([[0, 0], [0.3, 0], [0.3, 0.1], [0.1, 0.1], [0.1, 0.3], [0, 0.3]], dtype=float)
        outline = np.concatenate([np.linspace(a, b, int(round(np.linalg.norm(b - a) / h)), endpoint=False)
                                  for a, b in zip(corners, np.roll(corners, -1, axis=0))])
    points, faces = triangulate_outline(outline, h)
    np.testing.assert_array_equal(points[: len(outline)], outline)  # the outline is kept, in order
    p = points[faces]
    signed = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    assert (signed > 0).all()
    assert signed.sum() == pytest.approx(_shoelace(outline), rel=1e-9)  # covered exactly once
    assert np.degrees(igl.internal_angles(points, faces)).min() >= 25.0
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    lengths = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    assert np.mean(np.abs(lengths / h - 1) <= 0.35) >= 0.95


def test_pattern_rejects_open_or_clockwise_outlines():
    from tailor_warp.garments.pattern import Panel, Placement, line

    with pytest.raises(InvalidParameterError, match="closed outline"):
        Panel("p", [line("a", (0, 0), (1, 0)), line("b", (1, 0), (1, 1)), line("c", (1, 1.5), (0, 0))], Placement("torso"))
    with pytest.raises(InvalidParameterError, match="clockwise"):
        Panel("p", [line("a", (0, 0), (0, 1)), line("b", (0, 1), (1, 0)), line("c", (1, 0), (0, 0))], Placement("torso"))
    bow_tie = [(0, 0), (1, 0), (0.2, 1), (0.2, -0.5), (0.6, -0.5), (0, 1)]  # counter-clockwise overall, but crossing
    with pytest.raises(InvalidParameterError, match="crosses itself"):
        Panel("p", [line(f"e{k}", bow_tie[k], bow_tie[(k + 1) % 6]) for k in range(6)], Placement("torso"))


def test_pattern_rejects_a_dart_off_its_panel():
    from tailor_warp.garments.pattern import Dart, Panel, Pattern, Placement, line

    square = Panel("p", [line("hem", (0, 0), (1, 0)), line("side", (1, 0), (1, 1)), line("top", (1, 1), (0, 1)),
                         line("other", (0, 1), (0, 0))], Placement("torso"))
    open_edges = {("p", e): e for e in ("hem", "side", "top", "other")}
    start, tip = Dart("p", "top", 0.25, 0.4).line(square)
    np.testing.assert_allclose(start, [0.75, 1.0])
    np.testing.assert_allclose(tip, [0.75, 0.6])  # down the grain, into the panel
    for dart, words in ((Dart("p", "top", 0.5, 1.2), "deeper than the panel"), (Dart("p", "top", 1.0, 0.2), "expected 0 < at < 1"),
                        (Dart("p", "collar", 0.5, 0.2), "has no edge 'collar'")):
        with pytest.raises(InvalidParameterError, match=words):
            Pattern("square", "upper", [square], [], open_edges, darts=[dart])


# ----------------------------------------------------------------------------- acceptance checks

def check_garment(garment, body, template: str) -> None:
    import trimesh

    from tailor_warp.kernels import body_mesh, signed_distance

    v, f = garment.vertices, garment.faces
    # manifold: every undirected edge in at most two faces, every directed edge at most once
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, directed_count = np.unique(directed, axis=0, return_counts=True)
    assert directed_count.max() == 1, "faces are not consistently oriented"
    undirected, count = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert count.max() <= 2
    # every open edge lies on a labelled loop, and the labels are the template's
    open_edges = {tuple(e) for e in undirected[count == 1].tolist()}
    on_loops = set()
    for loops in garment.boundaries.values():
        for loop in loops:
            on_loops |= {tuple(sorted(e)) for e in zip(loop.tolist(), np.roll(loop, -1).tolist())}
    assert on_loops == open_edges
    assert set(garment.boundaries) == LABELS[template]
    # triangle quality at the target edge length
    assert np.degrees(igl.internal_angles(v, f)).min() >= 20.0
    lengths = np.linalg.norm(v[undirected[:, 0]] - v[undirected[:, 1]], axis=1)
    assert np.mean(np.abs(lengths / TARGET - 1) <= 0.35) >= 0.95
    # UV islands: inside the unit square, not flipped, bounding boxes apart
    uv = garment.uv.astype(np.float64)
    assert uv.min() >= 0.0 and uv.max() <= 1.0
    t = uv[garment.uv_faces]
    signed = (t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 1, 1] - t[:, 0, 1]) * (t[:, 2, 0] - t[:, 0, 0])
    assert (signed > 0).all()
    boxes = []
    for p in range(len(garment.panels)):
        corners = garment.uv_faces[garment.panel_of_face == p].ravel()
        boxes.append((uv[corners].min(axis=0), uv[corners].max(axis=0)))
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            apart = (boxes[i][1] < boxes[j][0]).any() or (boxes[j][1] < boxes[i][0]).any()
            assert apart, f"UV islands {garment.panels[i]} and {garment.panels[j]} overlap"
    # no penetration: 20k samples on the surface, winding-number signed distance
    samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(v, f, process=False), 20_000, seed=0)
    depth = signed_distance(samples, body_mesh(body.vertices, body.faces, sign="winding"))
    assert depth.min() >= -0.002, f"{(depth < -0.002).sum()} samples more than 2 mm inside the body"
    # mirror symmetry
    m = garment.mirror
    assert (m >= 0).all() and (m[m] == np.arange(len(m))).all()
    assert np.abs(v[m] * [-1.0, 1.0, 1.0] - v).max() <= 0.003
    # skin weights
    assert np.allclose(garment.skin_weights.sum(axis=1), 1.0, atol=1e-5)
    assert garment.skin_joints.min() >= 0 and garment.skin_joints.max() < len(body.skeleton.joint_names)


@pytest.mark.parametrize("template", TEMPLATES)
def test_every_template_on_the_average_body(template, built, bodies):
    check_garment(built(template), bodies["average"], template)


@pytest.mark.parametrize("body", ["tall_man", "heavy_woman", "child", "slim_woman"])
@pytest.mark.parametrize("template", ["tshirt", "trousers"])
def test_representative_templates_on_contrasting_bodies(template, body, built, bodies):
    check_garment(built(template, body), bodies[body], template)


@pytest.mark.slow
@pytest.mark.parametrize("body", ["tall_man", "heavy_woman", "child", "slim_woman"])
@pytest.mark.parametrize("template", TEMPLATES)
def test_every_template_on_every_body(template, body, built, bodies):
    check_garment(built(template, body), bodies[body], template)


def _tape_measure(body, y: float) -> float:
    """The body's girth at height ``y`` as a tape measure reads it: the convex hull's perimeter of the
    trimesh section loop around the body's centre line (arms and legs are other loops)."""
    import trimesh
    from scipy.spatial import ConvexHull

    section = trimesh.Trimesh(body.vertices, body.faces, process=False).section(plane_origin=[0, y, 0], plane_normal=[0, 1, 0])
    loops = [loop[:, [0, 2]] for loop in section.discrete]
    centre = min(loops, key=lambda loop: np.abs(loop[:, 0].mean()))
    ring = centre[ConvexHull(centre).vertices]
    return float(np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum())


@pytest.mark.parametrize("template", ["skirt_aline", "trousers"])
def test_the_interfaced_waistband_is_the_strip_of_pattern_below_the_waist(template, built):
    """The interfaced triangles (found along the 3D mesh) are the strip of BAND_WIDTH below the waist
    edge measured in the flat pattern (a KD-tree of each panel's waist points): the built garment is
    near its pattern, so the two agree but for a row of triangles at the strip's edge."""
    from scipy.spatial import cKDTree

    from tailor_warp.flatten import vertex_of_uv
    from tailor_warp.waistband import BAND_WIDTH, interfaced_faces

    g = built(template)
    band = interfaced_faces(g)
    waist = np.concatenate(g.boundaries["waist"])
    on_waist = np.isin(vertex_of_uv(g.faces, g.uv_faces, len(g.pattern_uv)), waist)
    distance = np.zeros(g.uv_faces.shape)
    for p in range(len(g.panels)):
        faces = g.panel_of_face == p
        corners = np.unique(g.uv_faces[faces])
        edge = corners[on_waist[corners]]
        distance[faces] = cKDTree(g.pattern_uv[edge]).query(g.pattern_uv[g.uv_faces[faces]])[0]
    assert band[distance.max(axis=1) < BAND_WIDTH - 0.006].all()
    assert not band[distance.min(axis=1) > BAND_WIDTH + 0.006].any()
    assert 0.8 < band.sum() / (distance.max(axis=1) < BAND_WIDTH).sum() < 1.25


@pytest.mark.parametrize("template", ["trousers", "shorts", "skirt_pencil", "skirt_aline"])
def test_bottoms_are_cut_to_the_body_at_the_waist_and_seat(template, bodies):
    """A waistband is cut to the body's girth where it sits plus WAISTBAND_EASE (it holds the garment
    up); trousers' panels meet round the seat at the hip girth plus the design's ease. Measured on the
    pattern's outlines against the body's own sections (both legs: each trousers panel is one leg's;
    a skirt's panels are cut on the fold)."""
    from tailor_warp.garments import designs
    from tailor_warp.garments.placement import horizontal_extent
    from tailor_warp.garments.sizing import body_sizes
    from tailor_warp.template_library import find_template

    body = bodies["average"]
    info = find_template(template, ())
    params = designs.checked_design(template, info.design, None)
    pattern = designs.FAMILIES[info.family](body_sizes(body), template, info.category, params)
    waist_y = body_sizes(body).heights["waist"] - params["rise_drop"]
    waist = 2.0 * sum(p.edge("waist").length() for p in pattern.panels)
    assert waist == pytest.approx(_tape_measure(body, waist_y) + designs.WAISTBAND_EASE, abs=0.01)
    if info.family == "trousers":
        hip_y = body.measurements["hip_height"]
        widths = []
        for p in pattern.panels:
            outline = np.vstack([e.dense()[:-1] for e in p.edges])
            lo, hi = horizontal_extent(outline, np.array([hip_y - waist_y]))
            widths.append(float(hi[0] - lo[0]))
        assert 2.0 * sum(widths) == pytest.approx(_tape_measure(body, hip_y) + params["ease"], abs=0.015)


def test_trousers_back_darts_are_slits_in_the_pattern_that_a_full_seat_opens(bodies, built):
    """Each back panel's dart: a seam of the panel to itself from its waistband into the panel, cut in the
    pattern only (the 3D garment is the one built without darts); flattened from a fuller seat, it opens
    into a wedge and the back panels are less strained than without darts."""
    from tailor_warp.flatten import flattened_pattern, pattern_strain, vertex_of_uv
    from tailor_warp.garments import build_garment
    from tailor_warp.sewing import garment_seams

    darted, plain = built("trousers"), build_garment("trousers", bodies["average"], {"back_darts": 0.0})
    np.testing.assert_array_equal(darted.vertices, plain.vertices)
    np.testing.assert_array_equal(darted.faces, plain.faces)
    seams = garment_seams(darted)
    own = seams.panel_a == seams.panel_b
    assert not (garment_seams(plain).panel_a == garment_seams(plain).panel_b).any()
    depth = darted.design["back_darts"]
    sewn_into = vertex_of_uv(darted.faces, darted.uv_faces, len(darted.pattern_uv))
    waist = set(np.concatenate(darted.boundaries["waist"]).tolist())
    assert sorted(darted.panels[p] for p in np.unique(seams.panel_a[own])) == ["back_leg_left", "back_leg_right"]
    for p in np.unique(seams.panel_a[own]):
        a, b = seams.a[own & (seams.panel_a == p)], seams.b[own & (seams.panel_a == p)]
        assert (sewn_into[a] == sewn_into[b]).all()  # both sides sewn into the same 3D edges
        tip = set(a.ravel().tolist()) & set(b.ravel().tolist())
        assert len(tip) == 1  # the sides meet only at the tip
        ends = [v for v in set(a.ravel().tolist()) if (a == v).sum() == 1 and v not in tip]
        assert len(ends) == 1 and sewn_into[ends[0]] in waist  # side a runs from the waistband to the tip
        leg = np.linalg.norm(darted.pattern_uv[a[:, 1]] - darted.pattern_uv[a[:, 0]], axis=1).sum()
        reach = np.linalg.norm(darted.pattern_uv[ends[0]] - darted.pattern_uv[next(iter(tip))])
        assert reach == pytest.approx(depth, abs=0.01) and leg < 1.2 * reach  # along mesh edges, near its line
    # a seat 3 cm fuller than the body's, over each buttock 15 cm below the waistband
    v = darted.vertices
    seat_y = v[np.concatenate(darted.boundaries["waist"]), 1].mean() - 0.15
    fuller = 0.03 * np.exp(-(((v[:, 1] - seat_y) / 0.07) ** 2 + ((np.abs(v[:, 0]) - 0.08) / 0.07) ** 2)) * (v[:, 2] < v[:, 2].mean())
    strain = {}
    for name, g in (("darted", darted), ("plain", plain)):
        g = dataclasses.replace(g, vertices=v - fuller[:, None] * [0.0, 0.0, 1.0])
        pattern, _ = flattened_pattern(g)
        on_back = np.isin(g.panel_of_face, [i for i, n in enumerate(g.panels) if n.startswith("back")])
        strain[name] = np.percentile(pattern_strain(g.vertices, g.faces, g.uv_faces, pattern)[on_back], 95)
        if name == "darted":
            assert np.linalg.norm(pattern[seams.a[own, 0]] - pattern[seams.b[own, 0]], axis=1).max() > 0.01  # opened
    assert strain["darted"] < strain["plain"] - 0.005


def test_a_gored_skirt_shares_the_girth_equally_and_sews_seams_of_one_length(bodies):
    """A straight skirt in ``gores`` panels: as many around the body, each as wide as its share of the
    girth at the hip (a fold panel's half pattern half of it) and all together the 2-gore cut's girth,
    both sides of every seam one length;
    and flattened again from the built shape, more gores strain less (a flat panel shears over the
    hips' double curvature in proportion to its width). Widths from the outlines at the hip level."""
    from tailor_warp.flatten import flattened_pattern
    from tailor_warp.garments import build_garment, designs
    from tailor_warp.garments.placement import horizontal_extent
    from tailor_warp.garments.sizing import body_sizes
    from tailor_warp.template_library import find_template

    body, info = bodies["average"], find_template("skirt_pencil", ())
    sizes = body_sizes(body)
    strain, girth = {}, {}
    for gores in (2, 4, 8):
        params = designs.checked_design("skirt_pencil", info.design, {"gores": gores})
        pattern = designs.FAMILIES["skirt"](sizes, "skirt_pencil", "lower", params)
        folds = [p for p in pattern.panels if p.fold is not None]
        assert len(folds) == 2 and len(folds) + 2 * (len(pattern.panels) - len(folds)) == gores
        hip_y = sizes.heights["hip"]  # the body's hip line: every panel spans it
        widths = {}
        for p in pattern.panels:
            outline = np.vstack([e.dense()[:-1] for e in p.edges])
            lo, hi = horizontal_extent(outline, np.array([hip_y]))
            widths[p.name] = float(hi[0] - lo[0]) * (2.0 if p.fold is not None else 1.0)
        np.testing.assert_allclose(list(widths.values()), widths["front"], rtol=1e-9)
        girth[gores] = sum(widths[p.name] * (1.0 if p.fold is not None else 2.0) for p in pattern.panels)  # one-sided: both sides
        for seam in pattern.seams:
            a, b = pattern.panel(seam.a[0]).edge(seam.a[1]), pattern.panel(seam.b[0]).edge(seam.b[1])
            assert a.length() == pytest.approx(b.length(), rel=1e-9)
        _, report = flattened_pattern(build_garment("skirt_pencil", body, {"gores": gores}))
        strain[gores] = report.strain_p95
    assert girth[4] == pytest.approx(girth[2], rel=1e-9) and girth[8] == pytest.approx(girth[2], rel=1e-9)  # one cut, more seams
    assert strain[8] < strain[4] < strain[2] and strain[8] < 0.5 * strain[2], strain
    with pytest.raises(InvalidParameterError, match="gores=3.0 is not an even whole number"):
        build_garment("skirt_pencil", body, {"gores": 3})
    with pytest.raises(InvalidParameterError, match="unknown design parameter of skirt_aline 'gores'"):
        build_garment("skirt_aline", body, {"gores": 4})  # a flared skirt is cut as cone pieces


def test_princess_seams_split_a_bodice_into_centre_and_side_panels(bodies):
    """A dress with princess seams: a centre panel on the fold and a side panel each side, front
    and back; both sides of every seam one length, each armhole one loop labelled as a tank top's are,
    and flattened again from the built shape it strains less than the 2-panel cut. A sleeved top takes its
    sleeve's cap in the armhole's two pieces; a top ending above the waist is cut without them."""
    from tailor_warp.flatten import flattened_pattern
    from tailor_warp.garments import build_garment, designs
    from tailor_warp.garments.sizing import body_sizes
    from tailor_warp.template_library import find_template

    body = bodies["average"]
    sizes = body_sizes(body)
    info = find_template("dress_sheath", ())
    pattern = designs.top(sizes, "dress_sheath", "full", designs.checked_design("dress_sheath", info.design, {"princess": 1}))
    assert [p.name for p in pattern.panels] == ["front", "front_side", "back", "back_side"]
    assert [p.fold for p in pattern.panels] == ["fold", None, "fold", None]
    for seam in pattern.seams:
        a, b = pattern.panel(seam.a[0]).edge(seam.a[1]), pattern.panel(seam.b[0]).edge(seam.b[1])
        assert a.length() == pytest.approx(b.length(), rel=1e-9), seam
    # the seam meets the armhole where the design says, at that parameter of the uncut armhole's cubic
    # (Bernstein form here, de Casteljau in the code); outside its range the parameter is refused
    plain = designs.top(sizes, "dress_sheath", "full", designs.checked_design("dress_sheath", info.design, {"princess": 0}))
    p0, p1, p2, p3 = plain.panel("front").edge("armhole").controls
    for t in (0.45, 0.65):
        cut = designs.top(sizes, "dress_sheath", "full",
                          designs.checked_design("dress_sheath", info.design, {"princess": 1, "princess_armhole": t}))
        bernstein = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2 + t ** 3 * p3
        np.testing.assert_allclose(cut.panel("front").edge("princess_upper").end, bernstein, atol=1e-12)
        np.testing.assert_allclose(cut.panel("front_side").edge("armhole_lower").end, bernstein, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="princess_armhole"):
        designs.checked_design("dress_sheath", info.design, {"princess_armhole": 0.9})
    strain = {}
    for princess in (0, 1):
        dress = build_garment("dress_sheath", body, {"princess": princess})
        assert {label: len(loops) for label, loops in dress.boundaries.items()} == {"neck": 1, "hem": 1, "armhole": 2}
        strain[princess] = flattened_pattern(dress)[1].strain_p95
    assert strain[1] < 0.6 * strain[0], strain
    # with sleeves, each cap half is cut where the armhole's two pieces meet: every cap piece as long as its armhole piece
    tshirt = designs.top(sizes, "tshirt", "upper", designs.checked_design("tshirt", find_template("tshirt", ()).design, {"princess": 1}))
    caps = {(s.a[1], s.b) for s in tshirt.seams if s.a[0] == "sleeve" and s.a[1].startswith("cap")}
    assert caps == {("cap_front", ("front", "armhole")), ("cap_front_lower", ("front_side", "armhole_lower")),
                    ("cap_back", ("back", "armhole")), ("cap_back_lower", ("back_side", "armhole_lower"))}
    for seam in tshirt.seams:
        a, b = tshirt.panel(seam.a[0]).edge(seam.a[1]), tshirt.panel(seam.b[0]).edge(seam.b[1])
        assert a.length() == pytest.approx(b.length(), rel=1e-4), seam
    assert "armhole" not in tshirt.boundaries.values()
    # the seams follow the side seam's curve below the waist: a top cropped above it is cut in front and back
    cropped = designs.checked_design("dress_sheath", info.design, {"princess": 1, "length": "cropped"})
    assert [p.name for p in designs.top(sizes, "dress_sheath", "full", cropped).panels] == ["front", "back"]


def test_an_elbow_seam_mitres_a_long_sleeve_along_the_arm(bodies):
    """A sleeve past the elbow with ``elbow_seam`` is cut in an upper and a forearm piece. Wrapped on
    their bones, both sides of the seam meet on the plane halving the elbow's bend (a mitre: each
    piece a straight tube, the pair a bent one); both sides of every seam one length; flattened again
    from the built shape it strains less than the one-piece sleeve. An elbow-length sleeve stays one
    piece; a seam value outside 0-1 is refused."""
    from tailor_warp.flatten import flattened_pattern
    from tailor_warp.garments import build_garment, designs
    from tailor_warp.garments.placement import place_panel
    from tailor_warp.garments.sizing import body_sizes
    from tailor_warp.template_library import find_template

    body = bodies["average"]
    sizes = body_sizes(body)
    info = find_template("longsleeve", ())
    plain = {"princess": 0}  # the bodice in a front and a back: this test is about the sleeve
    pattern = designs.top(sizes, "longsleeve", "upper", designs.checked_design("longsleeve", info.design, {**plain, "elbow_seam": 1}))
    assert [p.name for p in pattern.panels] == ["front", "back", "sleeve", "forearm"]
    for seam in pattern.seams:
        a, b = pattern.panel(seam.a[0]).edge(seam.a[1]), pattern.panel(seam.b[0]).edge(seam.b[1])
        assert a.length() == pytest.approx(b.length(), rel=1e-6), seam
    shoulder, elbow, wrist = sizes.arm_axis
    halving = (elbow - shoulder) / np.linalg.norm(elbow - shoulder) + (wrist - elbow) / np.linalg.norm(wrist - elbow)
    halving /= np.linalg.norm(halving)
    placed = {}
    for name in ("sleeve", "forearm"):
        panel = pattern.panel(name)
        outline = np.concatenate([e.dense()[:-1] for e in panel.edges])
        for edge in ("elbow_front", "elbow_back"):
            points = panel.edge(edge).resampled(16)
            placed[name, edge] = place_panel(panel, points if name == "sleeve" else points[::-1], outline, sizes)
    for edge in ("elbow_front", "elbow_back"):
        upper, lower = placed["sleeve", edge], placed["forearm", edge]
        assert np.abs((upper - elbow) @ halving).max() < 0.004, edge  # a straight cut: 18 mm off
        assert np.linalg.norm(upper - lower, axis=1).max() < 0.008, edge  # a straight cut: 36 mm apart
    strain = {}
    for seam in (0, 1):
        shirt = build_garment("longsleeve", body, {**plain, "elbow_seam": seam})
        assert len(shirt.panels) == (6 if seam else 4)
        assert {label: len(loops) for label, loops in shirt.boundaries.items()} == {"neck": 1, "hem": 1, "cuff_left": 1, "cuff_right": 1}
        strain[seam] = flattened_pattern(shirt)[1].strain_p95
    assert strain[1] < 0.7 * strain[0], strain
    elbow_length = designs.checked_design("longsleeve", info.design, {**plain, "elbow_seam": 1, "sleeve": "elbow"})
    assert [p.name for p in designs.top(sizes, "longsleeve", "upper", elbow_length).panels] == ["front", "back", "sleeve"]
    with pytest.raises(InvalidParameterError, match="elbow_seam"):
        build_garment("longsleeve", body, {"elbow_seam": 2})


def test_a_circle_skirt_hangs_in_flutes_that_keep_its_pattern(bodies):
    """A cone skirt spreading wider than a cone that clears the hips is placed in flutes: every ring of
    its annulus keeps its length in 3D (an isometric wrap along the rings), the hem hangs at the
    design's hem height, its mean radius is the hanging cone's, far inside the lampshade the smooth
    cone would stand out to, and it waves in and out around that. An A-line skirt stays a smooth
    cone: every point at radius spread x rho from the axis."""
    from tailor_warp.garments import designs
    from tailor_warp.garments.placement import place_panel
    from tailor_warp.garments.sizing import body_sizes
    from tailor_warp.template_library import find_template

    sizes = body_sizes(bodies["average"])
    info = find_template("skirt_circle", ())
    design = designs.checked_design("skirt_circle", info.design, {})
    front = designs.skirt(sizes, "skirt_circle", "lower", design).panel("front")
    pl = front.placement
    outline = np.concatenate([e.dense()[:-1] for e in front.edges])
    hem_edge, waist_edge = front.edge("hem"), front.edge("waist")
    rho_hem = np.linalg.norm(hem_edge.start - [0.0, pl.apex])
    rho_top = np.linalg.norm(waist_edge.start - [0.0, pl.apex])
    axis_z = sizes.torso_at(np.array([pl.apex_height]))[3][0]
    for rho in np.linspace(rho_top, rho_hem, 5):
        alpha = np.linspace(0.0, 2.0 * np.pi * pl.spread / 4.0, 400)  # the half panel's arc at this radius
        ring = np.stack([rho * np.sin(alpha), pl.apex - rho * np.cos(alpha)], axis=1)
        placed = place_panel(front, ring, outline, sizes)
        length_3d = np.linalg.norm(np.diff(placed, axis=0), axis=1).sum()
        assert length_3d == pytest.approx(rho * alpha[-1], rel=5e-3), rho
    hem = place_panel(front, hem_edge.resampled(400), outline, sizes)
    # the hem edge is a cubic through the arc (within 0.03 % of it), so its height wavers by microns
    assert hem[:, 1] == pytest.approx(designs.hem_height(sizes, design["length"], design["length_offset"]), abs=1e-4)
    radius = np.hypot(hem[:, 0], hem[:, 2] - axis_z)
    slant = rho_hem - rho_top
    assert radius.mean() == pytest.approx(pl.spread * rho_top + designs.HANG_SPREAD * slant, rel=0.05)
    assert radius.mean() < 0.75 * pl.spread * rho_hem  # the smooth cone's hem radius
    assert radius.max() - radius.min() > 0.05  # flutes, m from crest to trough
    aline = designs.checked_design("skirt_aline", find_template("skirt_aline", ()).design, {})
    a_front = designs.skirt(sizes, "skirt_aline", "lower", aline).panel("front")
    a_outline = np.concatenate([e.dense()[:-1] for e in a_front.edges])
    points = a_front.edge("hem").resampled(50)
    placed = place_panel(a_front, points, a_outline, sizes)
    rho = np.linalg.norm(points - [0.0, a_front.placement.apex], axis=1)
    a_axis_z = sizes.torso_at(np.array([a_front.placement.apex_height]))[3][0]
    np.testing.assert_allclose(np.hypot(placed[:, 0], placed[:, 2] - a_axis_z), a_front.placement.spread * rho, rtol=1e-9)


# ----------------------------------------------------------------------------- design parameters

def _loop_height(garment, label: str) -> float:
    return float(np.mean([garment.vertices[loop, 1].mean() for loop in garment.boundaries[label]]))


def test_design_parameters_move_hems_and_cuffs_to_body_landmarks(bodies):
    from tailor_warp.garments import build_garment

    body = bodies["average"]
    skirt = build_garment("skirt_aline", body, {"length": "knee"})
    assert abs(_loop_height(skirt, "hem") - body.measurements["knee_height"]) < 0.06
    shirt = build_garment("tshirt", body, {"sleeve": "elbow"})
    cuff = shirt.vertices[shirt.boundaries["cuff_left"][0]].mean(axis=0)
    assert np.linalg.norm(cuff - body.landmarks["elbow_left"]) < 0.07


def test_bad_design_parameters_and_names_are_rejected(bodies):
    from tailor_warp.garments import build_garment

    with pytest.raises(InvalidParameterError, match="did you mean 'ease'"):
        build_garment("tshirt", bodies["average"], {"eas": 0.1})
    with pytest.raises(InvalidParameterError, match="out of range"):
        build_garment("tshirt", bodies["average"], {"ease": 5.0})
    with pytest.raises(InvalidParameterError, match="sleeve length"):
        build_garment("tshirt", bodies["average"], {"sleeve": "very long"})
    with pytest.raises(InvalidParameterError, match="did you mean 'tshirt'"):
        build_garment("tshrt", bodies["average"])


# ----------------------------------------------------------------------------- posing, retargeting

def _surface_distance(points, vertices, faces) -> np.ndarray:
    d2, _, _ = igl.point_mesh_squared_distance(np.asarray(points, dtype=np.float64), np.asarray(vertices, dtype=np.float64), faces)
    return np.sqrt(d2)


@pytest.mark.parametrize("template", ["tshirt", "trousers"])
def test_garment_follows_the_body_through_its_skin_weights(template, built, bodies):
    from tailor_warp.body import arms_down_pose, pose_body, pose_skeleton, skin_points

    body = bodies["average"]
    garment = built(template)
    rotations = arms_down_pose(body, 1.0)
    bend = np.radians(35.0)  # and a knee bent forward
    knee = body.skeleton.joint_names.index("lowerleg01_L")
    frame = body.skeleton.rest_world[knee, :3, :3]
    about_x = np.array([[1, 0, 0], [0, np.cos(bend), -np.sin(bend)], [0, np.sin(bend), np.cos(bend)]])
    rotations[knee] = frame.T @ about_x @ frame
    posed_world = pose_skeleton(body.skeleton, rotations)
    posed_garment = skin_points(garment.vertices, garment.skin_joints, garment.skin_weights, body.skeleton, posed_world)
    posed_body = pose_body(body, rotations)
    assert np.abs(posed_body - body.vertices).max() > 0.1  # the pose really moves the body
    assert _surface_distance(posed_garment, posed_body, body.faces).max() <= 0.05


def test_retarget_moves_a_garment_onto_another_body(built, bodies):
    from tailor_warp.garments import retarget_garment
    from tailor_warp.kernels import body_mesh, signed_distance

    source, target = bodies["average"], bodies["heavy_woman"]
    moved = retarget_garment(built("tshirt"), source.vertices, target)
    assert signed_distance(moved.vertices, body_mesh(target.vertices, target.faces, sign="winding")).min() >= -0.002
    direct = built("tshirt", "heavy_woman")
    # roughly aligned with the shirt built for that body: hem and cuffs at the same places
    assert abs(_loop_height(moved, "hem") - _loop_height(direct, "hem")) < 0.05
    for cuff in ("cuff_left", "cuff_right"):
        a = moved.vertices[moved.boundaries[cuff][0]].mean(axis=0)
        b = direct.vertices[direct.boundaries[cuff][0]].mean(axis=0)
        assert np.linalg.norm(a - b) < 0.06
    assert np.percentile(_surface_distance(moved.vertices, target.vertices, target.faces), 95) < 0.08


# ----------------------------------------------------------------------------- USD layers and CLI

def test_garment_layer_validates_and_reads_back(built, bodies, tmp_path):
    from pxr import Sdf

    from tailor_warp.body import write_avatar
    from tailor_warp.sim.fabrics import fabric_named
    from tailor_warp.usd import validation_errors
    from tailor_warp.usd.garment import read_garments, write_garment_layer

    avatar = write_avatar(tmp_path, bodies["average"])
    shirt, trousers = built("tshirt"), built("trousers")
    layers = [write_garment_layer(avatar, g, fabric=fabric_named(g.fabric)) for g in (shirt, trousers)]
    for layer in layers:
        assert validation_errors(layer) == []
    assert validation_errors(avatar) == []
    root = Sdf.Layer.FindOrOpen(str(avatar))
    payloads = [root.GetPrimAtPath(f"/Avatar/Garments/{n}").payloadList.explicitItems[0].assetPath for n in ("tshirt", "trousers")]
    assert payloads == ["./garments/tshirt.usdc", "./garments/trousers.usdc"]  # crate layers, brought in as payloads
    back = {g.name: g for g in read_garments(avatar)}
    assert set(back) == {"tshirt", "trousers"}
    for original in (shirt, trousers):
        g = back[original.name]
        np.testing.assert_allclose(g.vertices, original.vertices, atol=1e-6)
        np.testing.assert_array_equal(g.faces, original.faces)
        np.testing.assert_array_equal(g.uv_faces, original.uv_faces)
        np.testing.assert_allclose(g.uv, original.uv)
        np.testing.assert_array_equal(g.mirror, original.mirror)
        np.testing.assert_array_equal(g.skin_joints, original.skin_joints)
        np.testing.assert_allclose(g.skin_weights, original.skin_weights)
        assert g.panels == original.panels and g.design == original.design and g.category == original.category
        assert {k: [x.tolist() for x in v] for k, v in g.boundaries.items()} == {k: [x.tolist() for x in v] for k, v in original.boundaries.items()}


def _tailor(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tailor_warp.cli", *args], capture_output=True, text=True, timeout=600, check=False)


def test_cli_lists_and_builds_templates(bodies, tmp_path):
    from tailor_warp.body import write_avatar
    from tailor_warp.usd import validation_errors

    listed = _tailor("templates", "list", "--json")
    assert listed.returncode == 0
    names = [t["name"] for t in json.loads(listed.stdout)]
    assert set(TEMPLATES) <= set(names)
    avatar = write_avatar(tmp_path, bodies["child"])
    result = _tailor("templates", "build", "skirt_pencil", "--avatar", str(avatar), "--param", "length=knee")
    assert result.returncode == 0, result.stderr
    assert validation_errors(tmp_path / "garments" / "skirt_pencil.usdc") == []
    bad = _tailor("templates", "build", "skirt_pencil", "--avatar", str(avatar), "--param", "flare=nan")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


# ----------------------------------------------------------------------------- one meaning per word

def test_every_fit_word_has_one_meaning_and_one_spelling():
    from tailor_warp import words
    from tailor_warp.spec import FIT_WORDS

    assert {k: set(v) for k, v in words.TABLES.items()} == {k: set(v) for k, v in FIT_WORDS.items()}
    assert words.canonical("length", "above_knee") == words.canonical("length", "Above Knee") == "above-knee"
    with pytest.raises(InvalidParameterError, match="sleeve length"):
        words.canonical("sleeve", "wrist")  # the old design-only spelling of "long" is gone


def test_the_grading_cuts_a_word_where_the_fit_measures_it(bodies):
    """Built with a word, the garment comes in on the fit's target for the same word: the fit
    only corrects the residual (measured by the verdict's per-vertex code)."""
    from tailor_warp.fit.targets import resolve_targets
    from tailor_warp.fit.verdict import target_measure
    from tailor_warp.garments import build_garment

    body = bodies["average"]
    m = body.measurements
    skirt = build_garment("skirt_aline", body, {"length": "midi"})
    (target,) = resolve_targets({"length": "midi"}, body, {"hem_height": 0.0}, skirt.design)
    assert target.value == pytest.approx(m["knee_height"] + 0.4 * (m["ankle_height"] - m["knee_height"]))
    hem = target_measure("hem_height", skirt.vertices, skirt, body, target.value)
    assert abs(hem.after - target.value) < 0.015


def test_a_flare_word_is_not_applied_twice():
    """A circle skirt cut "full" is asked no further flare by the fit; one cut at the manifest's 2.6
    is asked the ratio that brings it to "full"."""
    from tailor_warp.body import build_body
    from tailor_warp.fit.targets import resolve_targets
    from tailor_warp.template_library import find_template
    from tailor_warp.words import FLARE

    body = build_body()
    (cut_full,) = resolve_targets({"flare": "full"}, body, {"flare": 1.0}, {"flare": FLARE["full"]})
    assert cut_full.value == pytest.approx(1.0)
    manifest_flare = float(find_template("skirt_circle").design["flare"])
    (cut_default,) = resolve_targets({"flare": "full"}, body, {"flare": 1.0}, {"flare": manifest_flare})
    assert cut_default.value == pytest.approx(FLARE["full"] / manifest_flare)


def _library(folder, entries):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "manifest.json").write_text(json.dumps({"version": 1, "templates": entries}))
    return folder


def test_one_manifest_rule_for_defaults_and_duplicate_names(tmp_path):
    from tailor_warp.errors import InputFileError
    from tailor_warp.template_library import list_templates

    a = _library(tmp_path / "a", [{"name": "cape", "category": "upper"}, {"name": "tshirt", "category": "upper", "description": "mine"}])
    by_name = {t.name: t for t in list_templates([a])}
    assert by_name["cape"].symmetric is True and by_name["cape"].description == "" and by_name["cape"].fabric == "cotton"
    assert by_name["tshirt"].description == "mine"  # a user library replaces a built-in
    b = _library(tmp_path / "b", [{"name": "cape", "category": "upper"}])
    with pytest.raises(InvalidParameterError, match="'cape' is defined by both"):
        list_templates([a, b])
    twice = _library(tmp_path / "c", [{"name": "cape", "category": "upper"}, {"name": "cape", "category": "lower"}])
    with pytest.raises(InputFileError, match="names 'cape' twice"):
        list_templates([twice])
