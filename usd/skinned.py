"""The one skinned-mesh writer, shared by the body (and its proxy) and the garments.

A triangle Mesh with vertex normals (``igl.per_vertex_normals``, area-weighted) and ``extent``,
optional face-varying ``st``, and UsdSkel's joint influences (``primvars:skel:jointIndices`` and
``jointWeights``, identity ``geomBindTransform``). The ``skel:skeleton`` relationship is not
authored on the mesh: it is inherited from ``/Avatar`` (:func:`bind_skeleton`), so a garment or
groom payloaded into the avatar names no target outside its own prim (a payload's targets outside
its prim are dropped), and the layer alone still binds to the skeleton it sublayers.
"""

from __future__ import annotations

import igl
import numpy as np
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

from tailor_warp.usd.stage import AVATAR_PATH, new_layer_stage

SKELETON_PATH = f"{AVATAR_PATH}/Skeleton"


def bind_skeleton(prim: Usd.Prim) -> None:
    """``skel:skeleton`` -> ``/Avatar/Skeleton`` on ``prim`` (the SkelRoot), inherited by every skinned prim below."""
    UsdSkel.BindingAPI.Apply(prim).CreateSkeletonRel().SetTargets([Sdf.Path(SKELETON_PATH)])


def skinned_layer_stage() -> Usd.Stage:
    """A new layer stage whose ``/Avatar`` is a component SkelRoot bound to ``/Avatar/Skeleton``.

    Every layer holding skinned prims (body, garments, hair) starts this way, so each one opened
    alone binds its prims to the skeleton it composes, and a payload of it names no outside target.
    """
    stage = new_layer_stage()
    root = UsdSkel.Root.Define(stage, AVATAR_PATH)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)
    bind_skeleton(root.GetPrim())
    return stage


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) as float32; a vertex on no face gets zero."""
    normals = igl.per_vertex_normals(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int32))
    return np.nan_to_num(normals).astype(np.float32)


def extent(points: np.ndarray) -> Vt.Vec3fArray:
    points = np.asarray(points, dtype=np.float32)
    return Vt.Vec3fArray([Gf.Vec3f(*points.min(axis=0).tolist()), Gf.Vec3f(*points.max(axis=0).tolist())])


def author_shape(mesh: UsdGeom.Mesh, vertices: np.ndarray, faces: np.ndarray) -> None:
    """``points``, ``extent`` and vertex ``normals`` of ``mesh`` for one shape (on the current edit target)."""
    mesh.CreatePointsAttr().Set(Vt.Vec3fArray.FromNumpy(np.asarray(vertices, dtype=np.float32)))
    mesh.CreateExtentAttr().Set(extent(vertices))
    mesh.CreateNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(vertex_normals(vertices, faces)))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)


def define_skinned_mesh(stage: Usd.Stage, path: str, faces: np.ndarray, skin_joints: np.ndarray, skin_weights: np.ndarray,
                        vertices: np.ndarray | None = None, uv: np.ndarray | None = None,
                        uv_faces: np.ndarray | None = None) -> UsdGeom.Mesh:
    """A triangle Mesh at ``path`` skinned with (V, K) joint indices and weights.

    ``vertices`` None leaves the shape (points, extent, normals) to the caller, for example to
    author it inside variants (:func:`author_shape`); ``uv`` and ``uv_faces`` give face-varying ``st``.
    """
    faces = np.asarray(faces, dtype=np.int32)
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.reshape(-1)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    if vertices is not None:
        author_shape(mesh, vertices, faces)
    if uv is not None:
        st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying)
        st.Set(Vt.Vec2fArray.FromNumpy(np.asarray(uv, dtype=np.float32)))
        st.SetIndices(Vt.IntArray.FromNumpy(np.asarray(uv_faces, dtype=np.int32).reshape(-1)))
    author_skin(mesh.GetPrim(), skin_joints, skin_weights)
    return mesh


def author_skin(prim: Usd.Prim, skin_joints: np.ndarray, skin_weights: np.ndarray) -> None:
    """UsdSkel's vertex joint influences on ``prim`` from (V, K) joint indices and weights, bound at rest."""
    binding = UsdSkel.BindingAPI.Apply(prim)
    influences = skin_joints.shape[1]
    binding.CreateJointIndicesPrimvar(False, influences).Set(Vt.IntArray.FromNumpy(np.asarray(skin_joints, dtype=np.int32).reshape(-1)))
    binding.CreateJointWeightsPrimvar(False, influences).Set(Vt.FloatArray.FromNumpy(np.asarray(skin_weights, dtype=np.float32).reshape(-1)))
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))


def read_st(mesh: UsdGeom.Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The face-varying ``st`` that :func:`define_skinned_mesh` authors, read back as (T, 2) float32
    texture coordinates and (F, 3) int32 indices into them (``uv`` and ``uv_faces``)."""
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    return np.array(st.Get(), dtype=np.float32), np.array(st.GetIndices(), dtype=np.int32).reshape(-1, 3)


def read_skin(prim: Usd.Prim) -> tuple[np.ndarray, np.ndarray]:
    """The (V, K) joint indices and weights authored on ``prim``."""
    binding = UsdSkel.BindingAPI(prim)
    joints_pv, weights_pv = binding.GetJointIndicesPrimvar(), binding.GetJointWeightsPrimvar()
    k = joints_pv.GetElementSize()
    return (np.asarray(joints_pv.Get(), dtype=np.int32).reshape(-1, k),
            np.asarray(weights_pv.Get(), dtype=np.float32).reshape(-1, k))


__all__ = ["SKELETON_PATH", "author_shape", "author_skin", "bind_skeleton", "define_skinned_mesh", "extent", "read_skin", "read_st", "skinned_layer_stage", "vertex_normals"]
