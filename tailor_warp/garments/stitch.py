"""A half pattern made into one welded garment mesh: mesh the panels, mirror, sew.

Each panel of the half pattern is triangulated once in 2D and wrapped around the body (left
side). Mirroring then makes the whole garment: a panel cut on the fold gets its right half (the
fold line shared), a one-sided panel gets a twin on the right. Sewing welds the vertices of every
seam's two edges pairwise, which is why both edges of a seam are resampled with the same number
of segments. The 2D panel points stay the face-varying texture coordinates, so UV islands are
the flattened pattern pieces.
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np

from tailor_warp.errors import InvalidMeshError
from tailor_warp.garments.darts import cut_darts
from tailor_warp.garments.mesher import triangulate_outline
from tailor_warp.garments.pattern import Pattern
from tailor_warp.garments.placement import place_panel
from tailor_warp.garments.sizing import Sizes
from tailor_warp.mesh import pattern_edge_lengths

MIRROR = np.array([-1.0, 1.0, 1.0])


@dataclass
class Piece:
    """One whole panel of the garment: its 2D points, 3D points, faces and edge vertex runs."""

    name: str
    uv: np.ndarray  # (N, 2) meters in pattern space
    points: np.ndarray  # (N, 3)
    faces: np.ndarray  # (F, 3) into this piece
    edges: dict[str, np.ndarray]  # edge name -> vertex indices along the edge
    mirror: np.ndarray  # (N,) index of the mirror vertex in the mirror piece (or in this piece)
    mirror_piece: str
    clockwise: set[str]  # edges whose vertex order runs clockwise seen from outside (mirror images)


@dataclass
class StitchedMesh:
    """The welded garment with what the rest of the build needs."""

    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) into vertices
    pattern_uv: np.ndarray  # (T, 2) meters, one per piece vertex (and per twin a dart's slit gives one)
    uv_faces: np.ndarray  # (F, 3) into pattern_uv
    piece_of_uv: np.ndarray  # (T,) piece index of every uv point
    panels: list[str]
    panel_of_face: np.ndarray
    boundaries: dict[str, list[np.ndarray]]
    mirror: np.ndarray  # (V,)
    rest_lengths: np.ndarray  # (E,) pattern-space length of every mesh edge
    edges: np.ndarray  # (E, 2)


def _segment_counts(pattern: Pattern, h: float) -> dict[tuple[str, str], int]:
    counts = {}
    for p in pattern.panels:
        for e in p.edges:
            counts[(p.name, e.name)] = max(1, int(round(e.length() / h)))
    for seam in pattern.seams:
        n = max(counts[seam.a], counts[seam.b])
        counts[seam.a] = counts[seam.b] = n
    return counts


def _pieces(pattern: Pattern, sizes: Sizes, h: float) -> list[Piece]:
    counts = _segment_counts(pattern, h)
    pieces: list[Piece] = []
    for panel in pattern.panels:
        runs, outline, start = {}, [], 0
        for e in panel.edges:
            pts = e.resampled(counts[(panel.name, e.name)])[:-1]
            runs[e.name] = start + np.arange(len(pts) + 1)
            outline.append(pts)
            start += len(pts)
        outline = np.concatenate(outline)
        m = len(outline)
        runs = {k: v % m for k, v in runs.items()}
        uv, faces = triangulate_outline(outline, h, panel.name)
        points = place_panel(panel, uv, outline, sizes)
        if panel.fold is None:
            n = len(uv)
            ident = np.arange(n)
            pieces.append(Piece(f"{panel.name}_left", uv, points, faces, runs, ident, f"{panel.name}_right", set()))
            pieces.append(Piece(f"{panel.name}_right", uv * [-1.0, 1.0], points * MIRROR, faces[:, ::-1].copy(), dict(runs), ident,
                                f"{panel.name}_left", set(runs)))
            continue
        fold = runs[panel.fold]
        points[fold, 0] = 0.0
        n = len(uv)
        on_fold = np.zeros(n, dtype=bool)
        on_fold[fold] = True
        twin = np.full(n, -1)
        twin[on_fold] = np.flatnonzero(on_fold)
        twin[~on_fold] = n + np.arange(np.count_nonzero(~on_fold))
        all_uv = np.concatenate([uv, uv[~on_fold] * [-1.0, 1.0]])
        all_points = np.concatenate([points, points[~on_fold] * MIRROR])
        all_faces = np.concatenate([faces, twin[faces][:, ::-1]])
        edges = {}
        for name, run in runs.items():
            if name != panel.fold:
                edges[f"{name}_left"] = run
                edges[f"{name}_right"] = twin[run]
        mirror = np.concatenate([twin, np.flatnonzero(~on_fold)])
        clockwise = {name for name in edges if name.endswith("_right")}
        pieces.append(Piece(panel.name, all_uv, all_points, all_faces, edges, mirror, panel.name, clockwise))
    return pieces


def _sides(pattern: Pattern, ref: tuple[str, str]) -> tuple[tuple[str, str], tuple[str, str]]:
    """The (piece, edge) of ``ref`` on the left and on the right of the garment."""
    panel, edge = ref
    if pattern.panel(panel).fold is not None:
        return (panel, f"{edge}_left"), (panel, f"{edge}_right")
    return (f"{panel}_left", edge), (f"{panel}_right", edge)


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def stitch(pattern: Pattern, sizes: Sizes, h: float) -> StitchedMesh:
    """Mesh, place, mirror and sew ``pattern`` at target edge length ``h``."""
    pieces = _pieces(pattern, sizes, h)
    index = {p.name: i for i, p in enumerate(pieces)}
    offsets = np.concatenate([[0], np.cumsum([len(p.uv) for p in pieces])])
    points = np.concatenate([p.points for p in pieces])
    total = len(points)

    def run(ref: tuple[str, str]) -> np.ndarray:
        piece = pieces[index[ref[0]]]
        return offsets[index[ref[0]]] + piece.edges[ref[1]]

    def clockwise(ref: tuple[str, str]) -> bool:
        return ref[1] in pieces[index[ref[0]]].clockwise

    parent = np.arange(total)
    for seam in pattern.seams:
        a_left, a_right = _sides(pattern, seam.a)
        b_left, b_right = _sides(pattern, seam.b)
        pairs = [(a_left, a_right)] if seam.a == seam.b else [(a_left, b_left), (a_right, b_right)]
        for ra, rb in pairs:
            ia, ib = run(ra), run(rb)
            if len(ia) != len(ib):
                raise InvalidMeshError(f"pattern {pattern.name!r}: seam {ra} / {rb} has {len(ia)} and {len(ib)} vertices")
            # both pieces face outward, so a seam runs one way along one piece and the other way
            # along the other, like the two half-edges of a mesh edge
            if clockwise(ra) == clockwise(rb):
                ib = ib[::-1]
            for i, j in zip(ia.tolist(), ib.tolist()):
                ri, rj = _find(parent, i), _find(parent, j)
                if ri != rj:
                    parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([_find(parent, i) for i in range(total)])
    unique, weld = np.unique(roots, return_inverse=True)
    counts = np.bincount(weld).astype(np.float64)
    vertices = np.stack([np.bincount(weld, weights=points[:, k]) for k in range(3)], axis=1) / counts[:, None]

    uv_faces = np.concatenate([p.faces + offsets[i] for i, p in enumerate(pieces)])
    faces = weld[uv_faces]
    panel_of_face = np.concatenate([np.full(len(p.faces), i) for i, p in enumerate(pieces)])
    piece_of_uv = np.concatenate([np.full(len(p.uv), i) for i, p in enumerate(pieces)])
    pattern_uv = np.concatenate([p.uv for p in pieces])

    mirror_uv = np.concatenate([offsets[index[p.mirror_piece]] + p.mirror for p in pieces])
    mirror = np.full(len(unique), -1)
    mirror[weld] = weld[mirror_uv]
    if (mirror[mirror] != np.arange(len(mirror))).any():
        raise InvalidMeshError(f"pattern {pattern.name!r}: the sewn mesh is not mirror symmetric")
    # darts cut the pattern only: a slit point's twin is sewn into the same 3D vertex
    pattern_uv, uv_faces, piece_of_uv = cut_darts(pattern, [p.name for p in pieces], pattern_uv, uv_faces, piece_of_uv)

    edges, rest = pattern_edge_lengths(faces, uv_faces, pattern_uv)
    labels = {}
    for ref, label in pattern.boundaries.items():
        one_sided = pattern.panel(ref[0]).fold is None
        for side, r in zip(("left", "right"), _sides(pattern, ref)):
            name = f"{label}_{side}" if one_sided else label
            ids = weld[run(r)]
            for a, b in zip(ids[:-1].tolist(), ids[1:].tolist()):
                labels[(min(a, b), max(a, b))] = name
    boundaries = _labelled_loops(faces, labels, pattern.name)
    return StitchedMesh(vertices, faces.astype(np.int32), pattern_uv, uv_faces.astype(np.int32), piece_of_uv,
                        [p.name for p in pieces], panel_of_face.astype(np.int32), boundaries, mirror.astype(np.int32), rest, edges)


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Closed vertex loops along the edges used by one face only, in face order (libigl)."""
    _, count = np.unique(igl.boundary_facets(faces)[0].ravel(), return_counts=True)
    if (count > 2).any():
        raise InvalidMeshError("mesh boundary passes twice through one vertex: expected a manifold garment")
    return [np.asarray(loop, dtype=np.int32) for loop in igl.boundary_loop_all(faces)]


def _labelled_loops(faces: np.ndarray, labels: dict, name: str) -> dict[str, list[np.ndarray]]:
    out: dict[str, list[np.ndarray]] = {}
    for loop in boundary_loops(faces):
        votes: dict[str, int] = {}
        for a, b in zip(loop.tolist(), np.roll(loop, -1).tolist()):
            lab = labels.get((min(a, b), max(a, b)))
            if lab is not None:
                votes[lab] = votes.get(lab, 0) + 1
        if not votes:
            raise InvalidMeshError(f"pattern {name!r}: a boundary loop of {len(loop)} vertices has no label")
        label = max(votes, key=votes.get)
        base = label.rsplit("_", 1)[0]
        if label.endswith(("_left", "_right")) and (base in votes or f"{base}_left" in votes and f"{base}_right" in votes):
            # a loop around the body made of one-sided panels (a trouser waist), or of a fold panel's
            # edge and one-sided ones (a princess bodice's armhole): the fold panel's unsided label
            label = base
        out.setdefault(label, []).append(loop)
    return out
