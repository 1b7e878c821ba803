"""Body measurements taken the way a tailor takes them, from the real mesh.

Circumferences come from horizontal cross-sections of the mesh: the plane y = h cuts the mesh
into closed loops (one per limb and one for the torso); the torso loop is the one whose convex
hull contains the body's midline, and its girth is the perimeter of that hull, which is what a
tape measure pulled around the body reads (it bridges the hollow between the breasts or the
small of the back). A torso loop that has swallowed arm vertices (at and above the armpits) is
not a torso girth and is rejected.

Levels: the bust (or chest) is the most forward point of the torso between waist and shoulders;
the natural waist is the narrowest torso girth between hips and bust; the hip level is the
widest torso girth between crotch and waist; the armpit is the highest level where the arms are
still clear of the torso. The inseam is the crotch height above the floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEVEL_SAMPLES = 24  # slices per search band: ~5 mm apart on an adult torso


@dataclass(frozen=True)
class MeshEdges:
    """Unique edges of a triangle mesh and, per face, the index of each of its three edges."""

    edges: np.ndarray  # (E, 2)
    face_edges: np.ndarray  # (F, 3): edge opposite corner 0, 1 and 2 (libigl's order)

    @classmethod
    def of(cls, faces: np.ndarray) -> MeshEdges:
        import igl

        _, edges, edge_of, _, _ = igl.unique_edge_map(np.asarray(faces, dtype=np.int64))
        return cls(edges=edges, face_edges=edge_of.reshape(3, -1).T)


@dataclass(frozen=True)
class Loop:
    """One closed curve of a cross-section: its points and the mesh edge each point lies on."""

    points: np.ndarray  # (n, 3), unordered
    edge_vertices: np.ndarray  # (n, 2) vertex indices of the cut edges


def section_loops(vertices: np.ndarray, mesh: MeshEdges, y: float) -> list[Loop]:
    """The closed curves where the plane at height ``y`` cuts the mesh.

    Each crossing edge gives one point; two crossing edges of one face are neighbours on a curve,
    so the curves are the connected components of that neighbour graph.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    above = vertices[:, 1] > y
    crossing = above[mesh.edges[:, 0]] != above[mesh.edges[:, 1]]
    face_crossing = crossing[mesh.face_edges]
    faces = np.flatnonzero(face_crossing.sum(axis=1) == 2)
    if len(faces) == 0:
        return []
    cut = np.flatnonzero(crossing)
    node_of_edge = np.full(len(mesh.edges), -1)
    node_of_edge[cut] = np.arange(len(cut))
    pairs = node_of_edge[mesh.face_edges[faces][face_crossing[faces]].reshape(-1, 2)]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(cut), len(cut)))
    count, label = connected_components(graph, directed=False)
    ends = mesh.edges[cut]
    pa, pb = vertices[ends[:, 0]], vertices[ends[:, 1]]
    points = pa + ((y - pa[:, 1]) / (pb[:, 1] - pa[:, 1]))[:, None] * (pb - pa)
    return [Loop(points[label == i], ends[label == i]) for i in range(count)]


def hull_perimeter(points_xz: np.ndarray) -> float:
    """Perimeter of the 2-D convex hull of ``points_xz``: a tape measure pulled around them."""
    from scipy.spatial import ConvexHull

    ring = points_xz[ConvexHull(points_xz).vertices]
    return float(np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1).sum())


def torso_loop(vertices: np.ndarray, mesh: MeshEdges, is_arm: np.ndarray, y: float, midline_z: float) -> Loop | None:
    """The torso's cross-section at height ``y``; None where arms have merged into it (armpits)."""
    from scipy.spatial import ConvexHull, QhullError  # scipy loads on first use: `tailor --help` stays quick

    for loop in section_loops(vertices, mesh, y):
        if len(loop.points) < 8 or not loop.points[:, 0].min() < 0.0 < loop.points[:, 0].max():
            continue  # a limb or a finger: it cannot enclose the midline
        try:
            hull = ConvexHull(loop.points[:, [0, 2]])
        except QhullError:
            continue
        if np.any(hull.equations @ np.array([0.0, midline_z, 1.0]) > 1e-9):
            continue  # the midline lies outside: a limb or the two legs
        if is_arm[loop.edge_vertices].any(axis=1).mean() > 0.02:
            return None
        return loop
    return None


def torso_girth(vertices: np.ndarray, mesh: MeshEdges, is_arm: np.ndarray, y: float, midline_z: float) -> float | None:
    """Tape-measure girth of the torso at height ``y`` in meters (None: no clean torso loop)."""
    loop = torso_loop(vertices, mesh, is_arm, y, midline_z)
    return None if loop is None else hull_perimeter(loop.points[:, [0, 2]])


def girth_extremum(vertices, mesh, is_arm, low: float, high: float, midline_z: float, widest: bool) -> tuple[float, float]:
    """(height, girth) of the widest or narrowest clean torso girth between ``low`` and ``high``."""
    best = None
    for y in np.linspace(low, high, LEVEL_SAMPLES):
        girth = torso_girth(vertices, mesh, is_arm, float(y), midline_z)
        if girth is not None and (best is None or (girth > best[1] if widest else girth < best[1])):
            best = (float(y), girth)
    if best is None:
        raise ValueError(f"no torso cross-section between y={low:.3f} and y={high:.3f} m")
    return best


def body_measurements(
    vertices: np.ndarray, faces: np.ndarray, is_arm: np.ndarray, is_torso: np.ndarray, marks: dict[str, np.ndarray]
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Measurements in meters and the level landmarks (``bust``, ``waist``, ``hips``).

    ``is_arm`` marks vertices driven by the arms, ``is_torso`` those driven by the spine and
    pelvis (not arms, legs or head); ``marks`` are the skeletal landmarks.
    """
    midline_z = float(marks["hips_joint"][2])
    floor = float(vertices[:, 1].min())
    shoulder_y = 0.5 * (marks["shoulder_joint_left"][1] + marks["shoulder_joint_right"][1])
    hip_y = float(marks["hips_joint"][1])
    crotch_y = float(marks["crotch"][1])
    # Every section lies between crotch and shoulders: slicing only the faces there is ~3x faster.
    face_y = vertices[faces, 1]
    mesh = MeshEdges.of(faces[(face_y.max(axis=1) > crotch_y - 0.01) & (face_y.min(axis=1) < shoulder_y + 0.01)])

    # Bust: the most forward torso point in the upper half between hip joints and shoulders.
    chest = is_torso & (vertices[:, 1] > hip_y + 0.55 * (shoulder_y - hip_y)) & (vertices[:, 1] < shoulder_y)
    bust_y = float(vertices[chest][np.argmax(vertices[chest, 2]), 1])
    bust_girth = _clean_girth_near(vertices, mesh, is_arm, bust_y, crotch_y, midline_z)
    waist_y, waist_girth = girth_extremum(
        vertices, mesh, is_arm, hip_y + 0.25 * (bust_y - hip_y), hip_y + 0.75 * (bust_y - hip_y), midline_z, widest=False
    )
    hips_y, hips_girth = girth_extremum(vertices, mesh, is_arm, crotch_y + 0.02, waist_y - 0.04, midline_z, widest=True)
    armpit_y = _armpit_level(vertices, mesh, is_arm, waist_y, shoulder_y, midline_z)

    def arm_length(side: str) -> float:
        return float(
            np.linalg.norm(marks[f"elbow_{side}"] - marks[f"shoulder_{side}"])
            + np.linalg.norm(marks[f"wrist_{side}"] - marks[f"elbow_{side}"])
        )

    measurements = {
        "height": float(vertices[:, 1].max()) - floor,
        "bust_circumference": bust_girth,
        "waist_circumference": waist_girth,
        "hip_circumference": hips_girth,
        "inseam": crotch_y - floor,
        "arm_length": 0.5 * (arm_length("left") + arm_length("right")),
        "shoulder_width": float(np.linalg.norm(marks["shoulder_left"] - marks["shoulder_right"])),
        "bust_height": bust_y - floor,
        "waist_height": waist_y - floor,
        "hip_height": hips_y - floor,
        "crotch_height": crotch_y - floor,
        "armpit_height": float(armpit_y) - floor,
        "shoulder_height": float(0.5 * (marks["shoulder_left"][1] + marks["shoulder_right"][1])) - floor,
        "neck_base_height": float(marks["neck_base"][1]) - floor,
        "knee_height": float(0.5 * (marks["knee_left"][1] + marks["knee_right"][1])) - floor,
        "ankle_height": float(0.5 * (marks["ankle_left"][1] + marks["ankle_right"][1])) - floor,
    }
    levels = {
        name: _loop_centre(torso_loop(vertices, mesh, is_arm, y, midline_z), y)
        for name, y in (("bust", bust_y), ("waist", waist_y), ("hips", hips_y))
    }
    return measurements, levels


def _armpit_level(vertices, mesh, is_arm, low: float, high: float, midline_z: float) -> float:
    """Highest level (to 1 mm) between ``low`` and ``high`` where the arms are clear of the torso."""
    if torso_loop(vertices, mesh, is_arm, high, midline_z) is not None:
        return high
    while high - low > 1e-3:  # bisection: clear below the armpit, merged above it
        middle = 0.5 * (low + high)
        if torso_loop(vertices, mesh, is_arm, middle, midline_z) is None:
            high = middle
        else:
            low = middle
    return low


def _clean_girth_near(vertices, mesh, is_arm, y: float, low: float, midline_z: float) -> float:
    """Torso girth at ``y``, or at the nearest level below it where the arms are clear of the torso."""
    for level in np.linspace(y, low, 4 * LEVEL_SAMPLES):
        girth = torso_girth(vertices, mesh, is_arm, float(level), midline_z)
        if girth is not None:
            return girth
    raise ValueError(f"no torso cross-section below y={y:.3f} m")


def _loop_centre(loop: Loop | None, y: float) -> np.ndarray:
    """Centre of a torso cross-section (on the symmetry plane for a symmetric body)."""
    if loop is None:
        raise ValueError(f"no torso cross-section at y={y:.3f} m")
    xz = loop.points[:, [0, 2]]
    lo, hi = xz.min(axis=0), xz.max(axis=0)
    return np.array([0.5 * (lo[0] + hi[0]), y, 0.5 * (lo[1] + hi[1])])
