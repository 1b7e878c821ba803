"""The one documented config of what READY means: every threshold, with why it has its value.

A garment is READY when every check passes. GarmentCode (Korosteleva et al., GarmentCodeData)
is the starting point: its simulator fails a garment with more than 35 body-crossing edges or
more than 300 self-intersections, or that never reaches static equilibrium (all but 1.5 % of
vertices moving less than 0.03 cm per frame). Our garments are single meshes fitted to the body,
so several limits are tighter than theirs; each comment says why.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Thresholds:
    # --- before simulating: the mesh itself ---
    # Newton's validate_triangle_mesh warnings (degenerate, sliver, tiny-angle triangles): a cloth
    # mesh Newton itself complains about is not one we hand to a TD
    newton_mesh_issues: int = 0
    # edges shared by more than two triangles: the bending and self-contact adjacency Newton builds
    # (MeshAdjacency) assumes a 2-manifold, and no sewn garment has a three-way seam in one mesh
    non_manifold_edges: int = 0
    # triangles below this area [m^2] are degenerate: Newton's own bound (1 mm^2); our garments
    # are meshed at ~1 cm, so real triangles are ~50x larger
    min_triangle_area: float = 1.0e-6
    degenerate_triangles: int = 0
    # longest edge / shortest altitude above this is a sliver (Newton's bound, worst angle < ~3 deg):
    # its stiffness matrix is ill-conditioned and VBD's per-vertex solve rings on it
    max_aspect_ratio: float = 20.0
    sliver_triangles: int = 0
    # edge-through-triangle crossings at rest: a garment that already passes through itself cannot
    # be untangled by a penalty-contact solver; GarmentCode only counts after draping
    rest_self_intersections: int = 0
    # deepest garment vertex inside the body at rest [m]: the fit keeps garments at least 5 mm
    # outside (its collision margin), so 1 cm inside is a fitting failure, not skin compression
    rest_penetration_depth: float = 0.01

    # --- during and after the drape ---
    # frames at full gravity after the ramp [frames]: at least 0.5 s (60 fps), so a garment has
    # shown where its weight takes it before it can be called settled (the stop rule waits for it)
    full_gravity_frames: int = 30
    # any NaN/inf position fails outright (value 1 = non-finite)
    non_finite: int = 0
    # fastest particle at any frame [m/s]: a garment settling on a standing body moves at a few
    # cm/s; 5 m/s only happens when the solver injects energy (an explosion)
    max_speed: float = 5.0
    # growth of the garment's bounding-box diagonal (final / initial): a drape changes the
    # garment's extent by centimetres, an exploding solve by multiples
    extent_growth: float = 1.5
    # kinetic energy per kilogram of cloth at the last frame [J/kg] = half the mean squared speed:
    # 1e-3 is an rms speed of 4.5 cm/s, i.e. the garment has stopped falling
    kinetic_energy: float = 1.0e-3
    # GarmentCode's static equilibrium: vertices moving more than `static_motion` between the last
    # two frames; 0.03 cm in their cm units is 0.3 mm per frame (1.8 cm/s at 60 fps)
    static_motion: float = 3.0e-4
    non_static_percent: float = 1.5
    # cloth edges through body triangles plus body edges through cloth triangles after the drape
    # (a thin cloth fold can pierce the body between cloth vertices and a finger of body between
    # cloth edges: each direction sees what the other misses). GarmentCode allows 35 cloth edges
    # on its multi-panel garments; ours are one welded, fitted mesh that contact holds a particle
    # radius off the skin, so a handful is the most a clean drape leaves
    body_crossings: int = 10
    # points sampled uniformly over the draped cloth surface (seeded: the same garment gives the
    # same samples), and the share of them more than `surface_inside_depth` inside the body: the
    # vertex-only depth misses triangles that sag into the body between their corners
    surface_samples: int = 20_000
    surface_inside_depth: float = 0.002
    surface_inside_percent: float = 0.1
    # deepest cloth vertex inside the body after the drape [m]: contact holds particles a radius
    # (3 mm) off the skin, so more than 5 mm inside means the contact gave way
    penetration_depth: float = 0.005
    # cloth edges crossing cloth triangles after the drape. GarmentCode allows 300 across its
    # multi-panel garments; over the 60-row settle matrix (12 templates x 5 bodies) and the demo's
    # outfit every settled garment kept none (benchmarks/results/cpu-2026-12-24-f/matrix_60_summary.md),
    # so 10 leaves room for a fold that touches itself and still fails a garment that passes through itself
    self_intersections: int = 10
    # edges of one garment that cross another garment's triangles after the drape (a shirt hem
    # through the trouser waist). All garments are one Newton model, so the drape pushes layers
    # apart (and Style3D untangles layers that start crossed); what stays crossed shows in render
    # like a body crossing does, so the same limit as body_crossings (the demo's t-shirt over its
    # trousers: none)
    layer_crossings: int = 10
    # principal stretch - 1 against the sewing pattern (the rest shape the drape pulls toward) of
    # the worst triangle, and of the 95th percentile, after the drape. Woven fabric under its own
    # weight strains well under 1 %; a garment whose pattern is a size too small for its body
    # stretches 5-15 % everywhere; a triangle stretched 8 % is caught on the body (a snag)
    peak_strain: float = 0.08
    strain_p95: float = 0.02
    # how far the drape moved the design [m]: a fitted garment should fall onto the body by about
    # its ease; a mean move above 4 cm or any vertex moving 25 cm means the fitted shape was not
    # one the fabric can hold (a hem sliding off the hips, a sleeve falling off the shoulder)
    drift_mean: float = 0.04
    drift_max: float = 0.25

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


DEFAULT_THRESHOLDS = Thresholds()
