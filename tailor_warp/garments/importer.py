"""Users' own garments: read (OBJ, glTF/GLB, USD, PLY, STL), repair, orient, align, store.

What a file can get wrong, and what we do about it:

- units: USD says (``metersPerUnit``); otherwise the scale among meters, centimetres,
  millimetres and inches that makes the garment a plausible size for the body is taken;
- up axis: USD says (``upAxis``); glTF is Y up by its specification; otherwise (OBJ, PLY, STL)
  each candidate orientation (Y up, Z up, each facing either way) is registered to the body and
  the one whose surface lies closest to the body wins;
- place and pose: registration (:mod:`tailor_warp.garments.register`) puts the openings on the
  body's landmarks and turns the sleeves and legs onto its arms and legs;
- UVs that are a sewing pattern (one 3D/UV scale on every chart, a metric unit) are kept as the
  garment's metric pattern (``Garment.pattern_uv``) and its charts as its panels;
- polygons are triangulated (fans), coincident vertices welded, degenerate and duplicate faces
  removed; components much smaller than the largest are dropped with a warning, others kept;
- missing UVs are unwrapped with xatlas; the category, when not given, is the one whose
  alignment (tops hang from the shoulders, bottoms from the waist) fits the body best;
- what cannot be repaired (an empty file, a file that is not a mesh, nothing left after repair)
  raises ``InvalidMeshError``.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import numpy as np

from tailor_warp.errors import InputFileError, InvalidMeshError, InvalidParameterError, unknown_name_error
from tailor_warp.garments.register import (
    labelled_openings,
    mirror_partners,
    openings,
    registered,
    relaxed_to_source,
    sewing_pattern,
)
from tailor_warp.spec import GARMENT_CATEGORIES
from tailor_warp.types import Body, Garment

log = logging.getLogger(__name__)

MESH_SUFFIXES = (".obj", ".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz", ".ply", ".stl", ".off")
UNIT_SCALES = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
SMALL_COMPONENT = 0.02  # components with less than this fraction of the largest one's area are dropped
WELD_TOLERANCE = 1e-6  # of the bounding box diagonal
# file frame -> our frame (Y up, facing +Z): each row maps a file axis
ORIENTATIONS = {
    "y_up": np.eye(3),
    "y_up_back": np.diag([-1.0, 1.0, -1.0]),
    "z_up": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]).T,  # Blender: front is -Y
    "z_up_back": np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]).T,
}


@dataclasses.dataclass
class RawMesh:
    """Triangles as read from a file, with face-varying UVs when it has them."""

    vertices: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None
    uv_faces: np.ndarray | None
    meters_per_unit: float | None = None  # when the file says
    orientation: str | None = None  # when the file says


def read_mesh(path: Path | str) -> RawMesh:
    """The triangles of every mesh in ``path`` (scene transforms applied), in the file's frame."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"garment file {str(path)!r} does not exist")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise InvalidMeshError(f"garment file {str(path)!r} has suffix {path.suffix!r}: expected one of {', '.join(MESH_SUFFIXES)}")
    if path.stat().st_size == 0:
        raise InvalidMeshError(f"garment file {str(path)!r} is empty: expected a mesh")
    if path.suffix.lower() in (".usd", ".usda", ".usdc", ".usdz"):
        return _read_usd(path)
    return _read_trimesh(path)


def _read_trimesh(path: Path) -> RawMesh:
    import trimesh

    try:
        scene = trimesh.load(str(path), force="scene", process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh's loaders raise many types (ValueError, KeyError, struct.error...) for unreadable files
        raise InvalidMeshError(f"garment file {str(path)!r} cannot be read as a mesh: {type(exc).__name__}: {exc}") from None
    meshes = [g for g in scene.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces)] if scene is not None else []
    if not meshes:
        raise InvalidMeshError(f"garment file {str(path)!r} contains no triangles: expected a polygon mesh")
    vertices, faces, uvs, offset = [], [], [], 0
    has_uv = all(getattr(m.visual, "uv", None) is not None and len(m.visual.uv) == len(m.vertices) for m in meshes)
    for m in meshes:
        vertices.append(np.asarray(m.vertices, dtype=np.float64))
        faces.append(np.asarray(m.faces, dtype=np.int64) + offset)
        if has_uv:
            uvs.append(np.asarray(m.visual.uv, dtype=np.float64))
        offset += len(m.vertices)
    v, f = np.concatenate(vertices), np.concatenate(faces)
    orientation = "y_up" if path.suffix.lower() in (".gltf", ".glb") else None  # glTF 2.0 is Y up
    return RawMesh(v, f, np.concatenate(uvs) if has_uv else None, f.copy() if has_uv else None, None, orientation)


def _read_usd(path: Path) -> RawMesh:
    from pxr import Tf, Usd, UsdGeom

    try:
        stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as exc:  # what USD raises for a file it cannot open or parse
        raise InvalidMeshError(f"garment file {str(path)!r} cannot be opened as USD: {str(exc).strip().splitlines()[-1:]}") from None
    cache = UsdGeom.XformCache()
    vertices, faces, uvs, uv_faces, offset, uv_offset, all_uv = [], [], [], [], 0, 0, True
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        mesh = UsdGeom.Mesh(prim)
        points = np.asarray(mesh.GetPointsAttr().Get() or [], dtype=np.float64)
        counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get() or [], dtype=np.int64)
        indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get() or [], dtype=np.int64)
        if len(points) == 0 or len(counts) == 0:
            continue
        world = np.array(cache.GetLocalToWorldTransform(prim)).T  # USD row vectors -> column
        points = points @ world[:3, :3].T + world[:3, 3]
        tri = _fan_triangles(counts)
        vertices.append(points)
        faces.append(indices[tri] + offset)
        st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
        if st and st.HasValue():
            values = np.asarray(st.ComputeFlattened(), dtype=np.float64)
            if st.GetInterpolation() == UsdGeom.Tokens.faceVarying:
                uvs.append(values)
                uv_faces.append(tri + uv_offset)
            else:
                uvs.append(values)
                uv_faces.append(indices[tri] + uv_offset)
            uv_offset += len(values)
        else:
            all_uv = False
        offset += len(points)
    if not faces:
        raise InvalidMeshError(f"garment file {str(path)!r} contains no mesh: expected a UsdGeom.Mesh prim with faces")
    up = UsdGeom.GetStageUpAxis(stage)
    return RawMesh(np.concatenate(vertices), np.concatenate(faces), np.concatenate(uvs) if all_uv else None,
                   np.concatenate(uv_faces) if all_uv else None, float(UsdGeom.GetStageMetersPerUnit(stage)),
                   "z_up" if up == UsdGeom.Tokens.z else "y_up")


def _fan_triangles(counts: np.ndarray) -> np.ndarray:
    """Corner indices (T, 3) of the fan triangulation of polygons with ``counts`` corners."""
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    tris = [np.stack([np.full(c - 2, s), s + np.arange(1, c - 1), s + np.arange(2, c)], axis=1) for s, c in zip(starts, counts) if c >= 3]
    return np.concatenate(tris) if tris else np.zeros((0, 3), dtype=np.int64)


def repaired(raw: RawMesh, name: str) -> RawMesh:
    """Welded, without degenerate or duplicate faces, tiny components dropped (with a warning)."""
    v, f = raw.vertices, raw.faces
    if not np.isfinite(v).all():
        raise InvalidMeshError(f"garment {name!r} has non-finite vertex coordinates")
    diagonal = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
    if diagonal == 0:
        raise InvalidMeshError(f"garment {name!r} has all its vertices at one point")
    key = np.round(v / (WELD_TOLERANCE * diagonal)).astype(np.int64)
    _, first, weld = np.unique(key, axis=0, return_index=True, return_inverse=True)
    v, f = v[first], weld.ravel()[f]
    uv, uv_faces = raw.uv, raw.uv_faces
    area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]) & (area > (1e-7 * diagonal) ** 2)
    _, unique_faces = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    dup = np.ones(len(f), dtype=bool)
    dup[unique_faces] = False
    keep &= ~dup
    removed = int(len(f) - keep.sum())
    if removed:
        log.warning("garment %r: removed %d degenerate or duplicate faces", name, removed)
    f, area = f[keep], area[keep]
    if uv_faces is not None:
        uv_faces = uv_faces[keep]
    if len(f) == 0:
        raise InvalidMeshError(f"garment {name!r} has no usable faces after removing degenerate and duplicate ones")
    labels = _face_components(f, len(v))
    comp_area = np.bincount(labels, weights=area)
    small = comp_area < SMALL_COMPONENT * comp_area.max()
    if small.any():
        log.warning("garment %r: dropped %d tiny components (under %.0f%% of the largest)", name, int(small.sum()), 100 * SMALL_COMPONENT)
        keep = ~small[labels]
        f = f[keep]
        if uv_faces is not None:
            uv_faces = uv_faces[keep]
    if (~small).sum() > 1:
        log.warning("garment %r: kept %d separate components", name, int((~small).sum()))
    used = np.unique(f)
    remap = np.full(len(v), -1)
    remap[used] = np.arange(len(used))
    return dataclasses.replace(raw, vertices=v[used], faces=remap[f], uv=uv, uv_faces=uv_faces)


def _face_components(faces: np.ndarray, n: int) -> np.ndarray:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]]])
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, vertex_label = connected_components(graph, directed=False)
    return vertex_label[faces[:, 0]]


def _unwrapped(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    import xatlas

    _, indices, uvs = xatlas.parametrize(v.astype(np.float32), f.astype(np.uint32))
    return uvs.astype(np.float32), indices.astype(np.int32)


def _unit_scale(v: np.ndarray, body: Body) -> float:
    """The metric unit (m, cm, mm: a factor of ten apart, so the choice is clear) that makes the
    garment's largest extent most plausible for this body. Inches must be asked for."""
    extent = float((v.max(axis=0) - v.min(axis=0)).max())
    target = 0.6 * float(body.measurements["height"])
    return min((1.0, 0.01, 0.001), key=lambda s: abs(np.log(extent * s / target)))


def _fit_score(v: np.ndarray, body: Body) -> float:
    """Mean distance of the garment's vertices to the body surface (lower fits better)."""
    import igl

    sample = v[np.linspace(0, len(v) - 1, min(len(v), 3000)).astype(int)]
    d2, _, _ = igl.point_mesh_squared_distance(sample, np.asarray(body.vertices, dtype=np.float64), np.asarray(body.faces))
    return float(np.sqrt(d2).mean())


def import_garment(path: Path | str, body: Body, name: str, category: str | None = None, library_dir: Path | str | None = None,
                   description: str = "", units: str | None = None, device: str = "cpu") -> Garment:
    """The garment in ``path`` repaired, oriented, registered to ``body`` and skinned to it.

    ``units`` (``m``, ``cm``, ``mm``, ``in``) overrides what the file says or what is guessed.
    With ``library_dir`` it is also stored there (``<name>.npz`` + a manifest entry), so
    ``build_garment(name, other_body, library_dirs=[library_dir])`` retargets it to any body.
    """
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise InvalidParameterError(f"garment name {name!r} is not usable: expected letters, digits, '_' or '-'")
    if category is not None and category not in GARMENT_CATEGORIES:
        raise unknown_name_error("garment category", category, GARMENT_CATEGORIES)
    if units is not None and units not in UNIT_SCALES:
        raise unknown_name_error("unit", units, UNIT_SCALES)
    raw = repaired(read_mesh(path), name)
    if units is not None:
        scale = UNIT_SCALES[units]
    elif raw.meters_per_unit is not None:
        scale = raw.meters_per_unit
    else:
        scale = _unit_scale(raw.vertices, body)
    orientations = [raw.orientation] if raw.orientation is not None else list(ORIENTATIONS)
    categories = [category] if category is not None else list(GARMENT_CATEGORIES)
    best = None
    for o in orientations:
        oriented = raw.vertices * scale @ ORIENTATIONS[o].T
        for c in categories:
            placed, _ = registered(oriented, raw.faces, body, c)
            score = _fit_score(placed, body)
            if best is None or score < best[0]:
                best = (score, o, c, placed, oriented)
    _, orientation, category, vertices, modelled = best
    log.info("garment %r: %s, %.4g m per unit, category %s", name, orientation, scale, category)
    flip = np.linalg.det(ORIENTATIONS[orientation]) < 0
    faces = raw.faces[:, ::-1] if flip else raw.faces
    pattern = None
    if raw.uv is not None:
        uv, uv_faces = raw.uv.astype(np.float32), raw.uv_faces[:, ::-1] if flip else raw.uv_faces
        pattern = sewing_pattern(vertices, faces, raw.uv, uv_faces)
        if pattern is not None:
            log.info("garment %r: its UVs are a sewing pattern (%d panels, %g m per UV unit, spread %.1f %%)", name,
                     len(pattern.panels), pattern.meters_per_uv, 100 * pattern.spread)
    else:
        uv, uv_faces = _unwrapped(vertices, faces)
    vertices = relaxed_to_source(vertices, faces, modelled, body, device, mirror_partners(modelled))
    garment = _garment(name, category, vertices, faces.astype(np.int32), uv, np.asarray(uv_faces, dtype=np.int32), body,
                       *((pattern.panels, pattern.panel_of_face) if pattern else ()))
    if pattern is not None:
        garment = dataclasses.replace(garment, pattern_uv=pattern.uv_m)
    if library_dir is not None:
        store_in_library(garment, library_dir, body, description)
    return garment


def _garment(name: str, category: str, vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, uv_faces: np.ndarray,
             body: Body, panels: list[str] | None = None, panel_of_face: np.ndarray | None = None) -> Garment:
    from tailor_warp.garments.skinning import transfer_skin_weights

    if panel_of_face is None:
        panel_of_face = _face_components(faces, len(vertices)).astype(np.int32)
        panels = [f"part_{i}" for i in range(int(panel_of_face.max()) + 1)]
    try:
        boundaries = labelled_openings(vertices, openings(faces), category)
    except InvalidMeshError:
        log.warning("garment %r: its boundary is not manifold, so its openings are not labelled", name)
        boundaries = {}
    mirror = mirror_partners(vertices)
    joints, weights = transfer_skin_weights(vertices, faces, body)
    return Garment(name=name, template=name, category=category, vertices=vertices, faces=faces, uv=uv, uv_faces=uv_faces,
                   panels=panels, panel_of_face=panel_of_face, boundaries=boundaries, mirror=mirror,
                   skin_joints=joints, skin_weights=weights, fabric="cotton", design={})


def store_in_library(garment: Garment, library_dir: Path | str, body: Body, description: str = "") -> Path:
    """Save the garment's mesh as ``<name>.npz`` in ``library_dir`` and list it in the manifest."""
    from tailor_warp.atomic import ensure_writable_dir, write_atomic
    from tailor_warp.template_library import TemplateInfo, add_to_library

    folder = ensure_writable_dir(Path(library_dir))
    # the import body's vertices go with the mesh: a later body retargets from them without rebuilding it
    arrays = {"vertices": garment.vertices, "faces": garment.faces, "uv": garment.uv, "uv_faces": garment.uv_faces,
              "panel_of_face": garment.panel_of_face, "panels": np.array(garment.panels), "body_vertices": body.vertices}
    if garment.pattern_uv is not None:
        arrays["pattern_uv"] = garment.pattern_uv
    write_atomic(folder / f"{garment.name}.npz", lambda tmp: np.savez_compressed(tmp, **arrays))
    info = TemplateInfo(name=garment.name, category=garment.category, description=description or f"imported garment {garment.name}",
                        symmetric=bool((garment.mirror >= 0).mean() > 0.95), family="imported", folder=folder,
                        fabric=garment.fabric, mesh=f"{garment.name}.npz", body=dataclasses.asdict(body.spec))
    return add_to_library(folder, info)


def garment_from_library(info, body: Body, name: str | None = None, device: str = "cpu") -> Garment:
    """An imported template read from its library and retargeted from its import body onto ``body``."""
    from tailor_warp.garments.retarget import refined_for_body, retarget_garment

    path = Path(info.folder) / str(info.mesh)
    if not path.is_file():
        raise InputFileError(f"template {info.name!r}: mesh file {str(path)!r} is missing from its library")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    if "body_vertices" not in arrays:
        raise InputFileError(f"template {info.name!r}: {str(path)!r} was stored without its import body's vertices "
                             "(a library from before 2026-12-21): import the garment again with 'tailor templates import'")
    # openings and mirror partners of the mesh as modelled; retargeting skins it to ``body`` afterwards
    garment = _garment(name or info.name, info.category, arrays["vertices"], arrays["faces"].astype(np.int32),
                       arrays["uv"].astype(np.float32), arrays["uv_faces"].astype(np.int32), body,
                       [str(p) for p in arrays["panels"]], arrays["panel_of_face"].astype(np.int32))
    garment = dataclasses.replace(garment, template=info.name, fabric=info.fabric, pattern_uv=arrays.get("pattern_uv"))
    garment = retarget_garment(garment, arrays["body_vertices"], body, device=device)
    refined = refined_for_body(garment, body)
    if refined is None:
        return garment
    # openings, mirror partners and skin weights of the refined mesh, on the body it now fits
    out = _garment(garment.name, garment.category, refined.vertices, refined.faces, refined.uv, refined.uv_faces, body,
                   refined.panels, refined.panel_of_face)
    if (garment.mirror >= 0).all() and not (out.mirror >= 0).all():
        # the fit's vertex L_sym needs a garment that is its own mirror image; split edges whose
        # mirror image is no edge (a grid with its diagonals all one way) break that, and the
        # sample Chamfer it then falls back to shrank the pattern skirt 40 % in area: keep the triangles
        log.warning("garment %r: refining it for this body would break its mirror symmetry; kept as modelled", garment.name)
        return garment
    return dataclasses.replace(out, template=info.name, fabric=info.fabric, pattern_uv=refined.pattern_uv)
