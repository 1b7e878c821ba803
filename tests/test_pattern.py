"""The sewing pattern on a garment: seams and outlines read off the mesh, stored in the garment
layer and read back, flattened again from a fitted shape, exported as SVG and JSON.

The test garment is a tube sewn from two rectangular panels (front and back, W x H) bent
isometrically around a cylinder of circumference 2 W: its true pattern is known exactly, so the
re-flattened pattern, the seam lengths and the exported outlines are checked against geometry.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import trimesh

from tailor_warp.flatten import flattened_pattern, pattern_strain, vertex_of_uv
from tailor_warp.garments.pattern_export import pattern_json, pattern_svg
from tailor_warp.sewing import garment_seams, panel_outlines
from tailor_warp.sim.settle import panel_of_uv
from tailor_warp.types import Garment
from tailor_warp.uv_layout import pack_pieces

W, H, NU, NV = 0.5, 0.6, 20, 16
R = W / np.pi


def tube(pattern_scale: tuple[float, float] = (1.0, 1.0)) -> Garment:
    """Two W x H panels sewn into a tube of radius W / pi; panel p's pattern is scaled by pattern_scale[p]."""
    u, v = np.meshgrid(np.linspace(0, W, NU + 1), np.linspace(0, H, NV + 1), indexing="ij")
    grid = np.column_stack([u.ravel(), v.ravel()])
    idx = np.arange((NU + 1) * (NV + 1)).reshape(NU + 1, NV + 1)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1).reshape(-1, 4)
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    n = len(grid)
    vertices, vertex_of = [], []
    for p in range(2):
        theta = np.pi * grid[:, 0] / W + np.pi * p
        column = np.rint(grid[:, 0] / W * NU).astype(int) + NU * p  # welded columns around the tube
        vertex_of.append((column % (2 * NU)) * (NV + 1) + np.rint(grid[:, 1] / H * NV).astype(int))
        vertices.append(np.column_stack([R * np.cos(theta), grid[:, 1] + 0.5, R * np.sin(theta)]))
    vertex_of = np.concatenate(vertex_of)
    points = np.zeros((2 * NU * (NV + 1), 3))
    points[vertex_of] = np.concatenate(vertices)
    uv_faces = np.concatenate([tri, tri + n]).astype(np.int32)
    pattern = np.concatenate([grid * pattern_scale[0], grid * pattern_scale[1]])
    faces = vertex_of[uv_faces].astype(np.int32)
    # the cylinder's outward normal: reverse faces whose normal points in
    normal = np.cross(points[faces[:, 1]] - points[faces[:, 0]], points[faces[:, 2]] - points[faces[:, 0]])
    centre = points[faces].mean(axis=1) * [1, 0, 1]
    flip = np.einsum("ij,ij->i", normal, centre) < 0
    faces[flip] = faces[flip][:, ::-1]
    uv_faces[flip] = uv_faces[flip][:, ::-1]
    panel_of_face = np.repeat([0, 1], len(tri)).astype(np.int32)
    nv = len(points)
    g = Garment("tube", "synthetic_tube", "upper", points, faces, np.zeros((len(pattern), 2), np.float32), uv_faces,
                ["front", "back"], panel_of_face, {}, -np.ones(nv, np.int32), np.zeros((nv, 1), np.int32),
                np.ones((nv, 1), np.float32), pattern_uv=pattern)
    g.uv = pack_pieces(pattern, panel_of_uv(g))
    return g


def test_seams_and_outlines_match_the_mesh():
    g = tube()
    seams = garment_seams(g)
    # 3D boundary edges (trimesh) are the hem and the top; every other pattern boundary edge is
    # one side of a seam: two vertical seams of NV edges each
    mesh = trimesh.Trimesh(g.vertices, g.faces, process=False)
    boundary_3d = len(trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1))
    assert boundary_3d == 2 * 2 * NU and len(seams.a) == 2 * NV
    uv_index = vertex_of_uv(g.faces, g.uv_faces, len(g.pattern_uv))
    assert (uv_index[seams.a] == uv_index[seams.b]).all()  # both sides end on the same 3D vertices
    assert set(zip(seams.panel_a.tolist(), seams.panel_b.tolist())) <= {(0, 1), (1, 0)}
    outlines = panel_outlines(g.uv_faces, g.panel_of_face, 2)
    for loops in outlines:
        assert len(loops) == 1 and len(loops[0]) == 2 * (NU + NV)
        ring = g.pattern_uv[loops[0]]
        assert np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1).sum() == pytest.approx(2 * (W + H))


def test_flattening_recovers_the_pattern_that_sews_the_shape():
    g = tube(pattern_scale=(0.85, 1.0))  # the front's pattern 15 % too small for the tube
    assert np.percentile(pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv), 95) == pytest.approx(1 / 0.85 - 1, rel=1e-3)
    pattern, report = flattened_pattern(g)
    strain = pattern_strain(g.vertices, g.faces, g.uv_faces, pattern)
    # the tube is developable: its true pattern sews it without stretch (a chord is ~0.4 % shorter
    # than its arc at NU = 20 columns per half turn)
    assert report.strain_peak < 0.005 and report.strain_p95 == pytest.approx(float(np.percentile(strain, 95)))
    assert report.area_change["front"] == pytest.approx(1 / 0.85**2 - 1, rel=0.01)
    assert report.area_change["back"] == pytest.approx(0.0, abs=0.01)
    assert report.seam_mismatch_max < 1e-9
    # grain kept: each panel's v axis still runs along the tube's height
    front = pattern[np.unique(g.uv_faces[g.panel_of_face == 0])]
    assert np.ptp(front[:, 1]) == pytest.approx(H, rel=0.005) and np.ptp(front[:, 0]) == pytest.approx(W, rel=0.01)


def test_a_waistband_keeps_its_cut_length_when_flattened_from_a_looser_shape():
    g = tube()
    top = np.flatnonzero(np.isclose(g.vertices[:, 1], H + 0.5))
    g.boundaries = {"waist": [top[np.argsort(np.arctan2(g.vertices[top, 2], g.vertices[top, 0]))]]}
    g.vertices = g.vertices * [1.06, 1.0, 1.06]  # the fit left the whole tube, band and all, 6 % wider than cut
    pattern, _ = flattened_pattern(g)
    for p in range(2):
        outline = panel_outlines(g.uv_faces, g.panel_of_face, 2)[p][0]
        ring = pattern[outline]
        v_cut = g.pattern_uv[outline][:, 1]
        edge = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
        along = {y: np.isclose(v_cut, y) & np.isclose(np.roll(v_cut, -1), y) for y in (0.0, H)}
        # the band's edges are as long as cut; the hem keeps the 3D shape's length within 2 % (held
        # without drawing the panel in first, the band's 6 % would all come out of the hem)
        assert edge[along[H]].sum() == pytest.approx(W, rel=1e-6)
        assert edge[along[0.0]].sum() == pytest.approx(1.06 * W, rel=0.02)
    # the band is stretched against its pattern by what the fit added, the hem is not
    strain = pattern_strain(g.vertices, g.faces, g.uv_faces, pattern)
    tri_v = g.pattern_uv[g.uv_faces][:, :, 1].mean(axis=1)
    assert strain[tri_v > H - H / NV].mean() == pytest.approx(0.06, abs=0.01)
    assert strain[tri_v < H / NV].mean() < 0.02


def test_a_waistband_worn_over_another_garment_passes_round_it():
    from tailor_warp.waistband import WAISTBAND_EASE, band_lengths

    g = tube()
    top = np.flatnonzero(np.isclose(g.vertices[:, 1], H + 0.5))
    g.boundaries = {"waist": [top[np.argsort(np.arctan2(g.vertices[top, 2], g.vertices[top, 0]))]]}
    g.vertices = g.vertices * [1.08, 1.0, 1.08]  # the fitted band stands off what it is worn over
    cut = 2.0 * W  # both panels' top edges
    ring = lambda radius, y: np.column_stack([radius * np.cos(t), np.full_like(t, y), radius * np.sin(t)])
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    held = lambda under: sum(band_lengths(g, g.pattern_uv, under).values())
    assert held([]) == pytest.approx(cut)
    # a top tucked in under the band, 5 % larger round than the band was cut: the band is let out to pass round it
    tucked = ring(1.05 * R, H + 0.5)
    assert held([tucked]) == pytest.approx(1.05 * cut * np.cos(np.pi / 400) + WAISTBAND_EASE, rel=1e-3)
    # not what lies outside the band (a top worn over it), nor under it but out of the band's height, nor a smaller layer
    assert held([ring(1.5 * R, H + 0.5), ring(1.05 * R, H + 0.5 - 0.1), ring(0.8 * R, H + 0.5)]) == pytest.approx(cut)


def test_pattern_is_stored_in_the_garment_layer_and_read_back(tmp_path):
    from pxr import Usd, UsdGeom

    from tailor_warp.usd.garment import FITTED, garment_stage, shape_in_variant
    from tailor_warp.usd.materials import write_albedo
    from tailor_warp.usd.pattern import PATTERN_PRIMVAR, read_pattern
    from tailor_warp.usd.stage import save_stage, validation_errors

    (tmp_path / "textures").mkdir()
    write_albedo(tmp_path / "textures" / "tube_albedo.jpg", np.full((4, 4, 3), 0.5, np.float32))
    g = tube()
    g.fitted_vertices = g.vertices + [0.0, 0.01, 0.0]
    path = save_stage(garment_stage(g, "./textures/tube_albedo.jpg"), tmp_path / "tube.usda")
    assert validation_errors(path) == []
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath("/Avatar/Garments/tube")
    primvar = UsdGeom.PrimvarsAPI(prim).GetPrimvar(PATTERN_PRIMVAR)
    assert primvar.GetInterpolation() == UsdGeom.Tokens.faceVarying
    # USD's own flattening of the indexed primvar gives every corner its pattern point
    corners = np.asarray(primvar.ComputeFlattened())
    assert np.allclose(corners, g.pattern_uv[g.uv_faces.ravel()], atol=1e-7)
    assert np.allclose(read_pattern(prim), g.pattern_uv, atol=1e-7)
    # the fitted shape is the garment's "fitted" drape variant
    assert np.allclose(shape_in_variant(stage, prim, FITTED), g.fitted_vertices, atol=1e-6)
    seams = np.asarray(prim.GetAttribute("tailor:seamIndices").Get()).reshape(-1, 4)
    assert len(seams) == 2 * NV
    assert list(prim.GetAttribute("tailor:patternOutlineSizes").Get()) == [2 * (NU + NV)] * 2


def test_exported_svg_is_valid_and_its_panels_match_the_uv_charts():
    g = tube()
    root = ET.fromstring(pattern_svg(g))  # parses: valid XML
    ns = {"svg": "http://www.w3.org/2000/svg"}
    paths = root.findall("svg:path", ns)
    assert [p.get("id") for p in paths] == ["front", "back"]
    outlines = [loops[0] for loops in panel_outlines(g.uv_faces, g.panel_of_face, 2)]
    for path, outline in zip(paths, outlines):
        pts = np.array([[float(x) for x in pair.split()] for pair in path.get("d").strip("MZ ").split(" L ")])
        chart = g.uv[outline].astype(np.float64)
        # laid flat, the drawn panel is its uv chart up to one scale, a vertical flip and a shift
        a = np.column_stack([chart[:, 0], np.ones(len(chart))])
        sx, _ = np.linalg.lstsq(a, pts[:, 0], rcond=None)[0]
        sy, _ = np.linalg.lstsq(np.column_stack([chart[:, 1], np.ones(len(chart))]), pts[:, 1], rcond=None)[0]
        assert sx == pytest.approx(-sy, rel=1e-3) and sx > 0
        fitted_x = a @ np.linalg.lstsq(a, pts[:, 0], rcond=None)[0]
        assert np.abs(fitted_x - pts[:, 0]).max() < 0.05  # mm
    assert root.find("svg:line[@id='scale-bar']", ns) is not None
    labels = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text") if t.get("class") == "seam-label"]
    assert sorted(labels) == ["S1", "S1", "S2", "S2"]  # two seams, labelled on both panels


def test_exported_json_stitches_pair_equal_lengths():
    g = tube()
    spec = json.loads(json.dumps(pattern_json(g)))
    panels = spec["pattern"]["panels"]
    assert set(panels) == {"front", "back"} and spec["properties"]["units_in_meter"] == 100
    assert len(spec["pattern"]["stitches"]) == 2
    for side_a, side_b in spec["pattern"]["stitches"]:
        lengths = []
        for side in (side_a, side_b):
            v = np.array(panels[side["panel"]]["vertices"])
            ends = [panels[side["panel"]]["edges"][e]["endpoints"] for e in side["edges"]]
            lengths.append(sum(np.linalg.norm(v[j] - v[i]) for i, j in ends))
        assert lengths[0] == pytest.approx(lengths[1]) == pytest.approx(100 * H)


def test_cli_exports_and_rejects_bad_input(tmp_path, capsys):
    from tailor_warp.cli import main
    from tailor_warp.usd.garment import garment_stage
    from tailor_warp.usd.stage import save_stage

    layer = save_stage(garment_stage(tube(), "./textures/tube_albedo.jpg"), tmp_path / "tube.usda")
    assert main(["pattern", "export", str(layer), "--garment", "tube", "-o", str(tmp_path / "out" / "tube.svg")]) == 0
    ET.parse(tmp_path / "out" / "tube.svg")
    assert json.loads((tmp_path / "out" / "tube.json").read_text())["properties"]["name"] == "tube"
    assert main(["pattern", "export", str(layer), "--garment", "skirt", "-o", str(tmp_path / "x.svg")]) == 2
    assert "skirt" in capsys.readouterr().err
    assert main(["pattern", "export", str(layer), "--garment", "tube", "-o", str(tmp_path / "x.pdf")]) == 2


def sleeve() -> Garment:
    """One W x H panel closed into a tube by sewing its left edge to its right (a sleeve's underarm)."""
    u, v = np.meshgrid(np.linspace(0, W, NU + 1), np.linspace(0, H, NV + 1), indexing="ij")
    grid = np.column_stack([u.ravel(), v.ravel()])
    idx = np.arange((NU + 1) * (NV + 1)).reshape(NU + 1, NV + 1)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1).reshape(-1, 4)
    uv_faces = np.concatenate([quads[:, [0, 2, 1]], quads[:, [0, 3, 2]]]).astype(np.int32)
    column = np.rint(grid[:, 0] / W * NU).astype(int) % NU
    vertex_of = column * (NV + 1) + np.rint(grid[:, 1] / H * NV).astype(int)
    theta = 2 * np.pi * np.arange(NU) / NU
    r = W / (2 * np.pi)
    points = np.column_stack([np.repeat(r * np.cos(theta), NV + 1), np.tile(np.linspace(0, H, NV + 1), NU),
                              np.repeat(r * np.sin(theta), NV + 1)])
    faces = vertex_of[uv_faces].astype(np.int32)
    nv = len(points)
    return Garment("sleeve", "synthetic_sleeve", "upper", points, faces, np.zeros((len(grid), 2), np.float32), uv_faces,
                   ["sleeve"], np.zeros(len(uv_faces), np.int32), {}, -np.ones(nv, np.int32), np.zeros((nv, 1), np.int32),
                   np.ones((nv, 1), np.float32), pattern_uv=grid)


def test_a_panel_sewn_to_itself_is_one_seam_with_its_sides_apart():
    g = sleeve()
    seams = garment_seams(g)
    assert len(seams.a) == NV and (seams.panel_a == 0).all() and (seams.panel_b == 0).all()
    # side a all on one edge of the panel (u = 0 or u = W), side b all on the other
    ua, ub = g.pattern_uv[seams.a][:, :, 0], g.pattern_uv[seams.b][:, :, 0]
    assert np.ptp(ua) == 0 and np.ptp(ub) == 0 and abs(ua[0, 0] - ub[0, 0]) == pytest.approx(W)
    (side_a, side_b), = pattern_json(g)["pattern"]["stitches"]
    assert len(side_a["edges"]) == len(side_b["edges"]) == NV
