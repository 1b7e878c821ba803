"""The hair acceptance matrix: every style x a long and a short length x 3 bodies (slow).

Per groom: no strand point more than 1 mm inside the body (libigl's winding-number signed
distance), roots within 1 mm of the body's own scalp triangles, scalp strand lengths within 10 %
of the style's nominal length, and the curl measured from the strands inside the style's range.
"""

from __future__ import annotations

import igl
import numpy as np
import pytest
from test_hair import curl_turns_per_10cm, signed_distance_igl

from tailor_warp.body import build_body
from tailor_warp.hair import CURLS, STYLES, grow_hair, nominal_length
from tailor_warp.spec import HAIR_STYLES, BodySpec, HairSpec

BODIES = {
    "default": BodySpec(),
    "tall_slim_man": BodySpec(phenotypes={"gender": 0.0, "weight": 0.1, "muscle": 0.4}, height_cm=192),
    "short_heavy_woman": BodySpec(phenotypes={"gender": 1.0, "weight": 1.0}, height_cm=152),
}


@pytest.fixture(scope="module")
def bodies():
    return {name: build_body(spec) for name, spec in BODIES.items()}


@pytest.mark.slow
@pytest.mark.parametrize("body_name", list(BODIES))
@pytest.mark.parametrize("length", ["long", "short"])
@pytest.mark.parametrize("style", HAIR_STYLES)
def test_every_style_and_length_on_three_bodies(bodies, body_name, style, length):
    body = bodies[body_name]
    spec = HairSpec(style=style, length=length, facial_hair="beard")
    hair = grow_hair(spec, body, strands=2000, seed=11)
    points = np.concatenate([g.points.reshape(-1, 3) for g in hair.grooms]).astype(np.float64)
    sd, _ = signed_distance_igl(points, body.vertices, body.faces)
    assert sd.min() > -0.001, f"{style}/{length}/{body_name}: a point {-sd.min() * 1e3:.2f} mm inside"
    scalp_mask = np.zeros(len(body.vertices), dtype=bool)
    scalp_mask[body.scalp] = True
    scalp_faces = body.faces[scalp_mask[body.faces].all(axis=1)].astype(np.int64)
    scalp = hair.groom("Scalp")
    if nominal_length(spec) == 0.0:
        assert scalp is None
        return
    roots = scalp.points[:, 0].astype(np.float64)
    assert np.sqrt(igl.point_mesh_squared_distance(roots, body.vertices, scalp_faces)[0]).max() < 0.001
    measured = np.linalg.norm(np.diff(scalp.points.astype(np.float64), axis=1), axis=2).sum(axis=1)
    ratio = measured / nominal_length(spec)
    assert ratio.min() > 0.9 and ratio.max() < 1.1, f"length ratios {ratio.min():.3f}..{ratio.max():.3f}"
    curl = CURLS[STYLES[hair.style].curl]
    if curl.period_m[1] > 0.0 and STYLES[hair.style].gather == "none":
        radius, period = np.mean(curl.radius_m), np.mean(curl.period_m)
        step = nominal_length(spec) / np.hypot(1.0, 2 * np.pi * radius / period) / (scalp.points_per_strand - 1)
        turns = np.array([curl_turns_per_10cm(s, round(period / step)) for s in scalp.points[:100].astype(np.float64)])
        low, high = curl.turns_per_10cm
        assert low * 0.8 <= np.median(turns) <= high * 1.2, f"median {np.median(turns):.2f} turns / 10 cm"
