"""The body layer (``body.usda``) and reading a ``Body`` back from an avatar.

Layout under ``/Avatar`` (a SkelRoot):

- ``Skeleton``: joints as USD joint paths (``root/pelvis_L/...``), ``bindTransforms`` (rest world)
  and ``restTransforms`` (rest local). No ``skel:animationSource`` is bound, so the skeleton rests
  until a shot binds an animation on the SkelRoot or on the Skeleton (a binding here would be the
  strongest opinion and silently win over any a referencing shot makes). ``Skeleton/RestPose``, a
  SkelAnimation holding the rest pose, stays available, unbound, as a starting point to pose from.
- ``Body``: the skinned Mesh (SkelBindingAPI: ``skel:skeleton``, joint indices and weights,
  ``geomBindTransform`` identity), face-varying ``st``, vertex normals, bound to ``Looks/Skin``;
  a collider of its own triangles (UsdPhysics, see :mod:`tailor_warp.usd.physics`).
- What USD has no schema for is stored as ``tailor:`` attributes on ``Body`` (landmarks,
  measurements, phenotypes, scalp vertices, the BodySpec as JSON), so ``read_body`` rebuilds the
  ``Body`` from the files alone.

Matrices: ``Body`` uses column vectors (translation in ``T[:3, 3]``), USD row vectors, so every
matrix is transposed at this boundary.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

from tailor_warp.errors import InputFileError
from tailor_warp.spec import BodySpec
from tailor_warp.types import Body, Skeleton
from tailor_warp.usd.materials import bind_material, define_preview_material
from tailor_warp.usd.physics import author_collider
from tailor_warp.usd.stage import AVATAR_PATH, new_layer_stage, open_stage, save_stage, tailor_attribute

SKELETON_PATH = f"{AVATAR_PATH}/Skeleton"
REST_ANIMATION_PATH = f"{SKELETON_PATH}/RestPose"
BODY_PATH = f"{AVATAR_PATH}/Body"
SKIN_MATERIAL_PATH = f"{AVATAR_PATH}/Looks/Skin"
SKIN_ROUGHNESS = 0.55


def joint_paths(skeleton: Skeleton) -> list[str]:
    """USD joint tokens: each joint's path from the root, e.g. ``root/spine05/spine04``."""
    paths: list[str] = []
    for name, parent in zip(skeleton.joint_names, skeleton.parents):
        paths.append(name if parent < 0 else f"{paths[parent]}/{name}")
    return paths


def _matrices(transforms: np.ndarray) -> Vt.Matrix4dArray:
    return Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in transforms])


def _from_matrices(matrices) -> np.ndarray:
    return np.array([np.array(m).T for m in matrices], dtype=np.float64)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3)."""
    corners = vertices[faces]
    face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)


def body_stage(body: Body, albedo_rel_path: str) -> Usd.Stage:
    """The body layer as an in-memory stage (Y up, meters, ``/Avatar`` default prim)."""
    from tailor_warp.body.posing import rest_local

    stage = new_layer_stage()
    root = UsdSkel.Root.Define(stage, AVATAR_PATH)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)

    skeleton = body.skeleton
    joints = joint_paths(skeleton)
    skel = UsdSkel.Skeleton.Define(stage, SKELETON_PATH)
    skel.CreateJointsAttr(joints)
    skel.CreateJointNamesAttr(skeleton.joint_names)
    skel.CreateBindTransformsAttr(_matrices(skeleton.rest_world))
    local = rest_local(skeleton)
    skel.CreateRestTransformsAttr(_matrices(local))
    animation = UsdSkel.Animation.Define(stage, REST_ANIMATION_PATH)
    animation.CreateJointsAttr(joints)
    animation.SetTransforms(_matrices(local), Usd.TimeCode.Default())

    mesh = UsdGeom.Mesh.Define(stage, BODY_PATH)
    points = body.vertices.astype(np.float32)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(body.faces), 3, dtype=np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(body.faces.reshape(-1).astype(np.int32)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(vertex_normals(body.vertices, body.faces).astype(np.float32)))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*points.min(axis=0).tolist()), Gf.Vec3f(*points.max(axis=0).tolist())]))
    st = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying)
    st.Set(Vt.Vec2fArray.FromNumpy(body.uv.astype(np.float32)))
    st.SetIndices(Vt.IntArray.FromNumpy(body.uv_faces.reshape(-1).astype(np.int32)))

    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    influences = body.skin_joints.shape[1]
    binding.CreateJointIndicesPrimvar(False, influences).Set(Vt.IntArray.FromNumpy(body.skin_joints.reshape(-1).astype(np.int32)))
    binding.CreateJointWeightsPrimvar(False, influences).Set(Vt.FloatArray.FromNumpy(body.skin_weights.reshape(-1).astype(np.float32)))
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))

    material = define_preview_material(stage, SKIN_MATERIAL_PATH, albedo_rel_path, roughness=SKIN_ROUGHNESS)
    bind_material(mesh.GetPrim(), material)
    author_collider(mesh.GetPrim())
    _author_body_data(mesh.GetPrim(), body)
    return stage


def define_pose_animation(stage: Usd.Stage, path: Sdf.Path | str, skeleton: Skeleton,
                          rotations: np.ndarray, time: float | None = None) -> UsdSkel.Animation:
    """A SkelAnimation at ``path`` holding the pose of per-joint local ``rotations`` (J, 3, 3) at ``time``.

    The transforms follow :func:`tailor_warp.body.posing.pose_skeleton` (rest local transform times
    the rotation), for every joint, so binding it poses the avatar as our own skinning would.
    ``time`` None authors the default value; defining it again at other times adds time samples
    (the key poses of a motion).
    """
    from tailor_warp.body.posing import rest_local, rotations_array

    local = rest_local(skeleton)
    local[:, :3, :3] = local[:, :3, :3] @ rotations_array(skeleton, rotations)
    animation = UsdSkel.Animation.Define(stage, Sdf.Path(str(path)))
    animation.CreateJointsAttr(joint_paths(skeleton))
    animation.SetTransforms(_matrices(local), Usd.TimeCode.Default() if time is None else Usd.TimeCode(time))
    return animation


def _author_body_data(prim: Usd.Prim, body: Body) -> None:
    def attr(name: str, type_name, value) -> None:
        prim.CreateAttribute(f"tailor:{name}", type_name, custom=True).Set(value)

    names = list(body.landmarks)
    attr("landmarkNames", Sdf.ValueTypeNames.TokenArray, names)
    attr("landmarkPoints", Sdf.ValueTypeNames.Point3dArray, Vt.Vec3dArray.FromNumpy(np.array([body.landmarks[n] for n in names])))
    attr("measurementNames", Sdf.ValueTypeNames.TokenArray, list(body.measurements))
    attr("measurementValues", Sdf.ValueTypeNames.DoubleArray, list(body.measurements.values()))
    attr("phenotypeNames", Sdf.ValueTypeNames.TokenArray, list(body.phenotypes))
    attr("phenotypeValues", Sdf.ValueTypeNames.DoubleArray, list(body.phenotypes.values()))
    attr("scalpVertices", Sdf.ValueTypeNames.IntArray, Vt.IntArray.FromNumpy(body.scalp.astype(np.int32)))
    attr("bodySpec", Sdf.ValueTypeNames.String, json.dumps(dataclasses.asdict(body.spec), sort_keys=True))


def write_body_layer(path: Path | str, body: Body, albedo_rel_path: str) -> Path:
    """Write ``body.usda`` at ``path`` atomically; the albedo path is relative to that file."""
    return save_stage(body_stage(body, albedo_rel_path), path)


def read_body(avatar_usda_path: Path | str) -> Body:
    """The ``Body`` stored in an avatar (``avatar.usda`` or ``body.usda``) written by ``write_avatar``."""
    stage = open_stage(avatar_usda_path)
    mesh_prim, skel_prim = stage.GetPrimAtPath(BODY_PATH), stage.GetPrimAtPath(SKELETON_PATH)
    if not (mesh_prim and mesh_prim.IsA(UsdGeom.Mesh) and skel_prim and skel_prim.IsA(UsdSkel.Skeleton)):
        raise InputFileError(
            f"USD file {str(avatar_usda_path)!r} has no body: expected a Mesh at {BODY_PATH} and a Skeleton at "
            f"{SKELETON_PATH}, as written by 'tailor body'"
        )

    def get(name: str):
        return tailor_attribute(mesh_prim, name, avatar_usda_path, "rewrite it with 'tailor body'")

    skel = UsdSkel.Skeleton(skel_prim)
    joints = [str(j) for j in skel.GetJointsAttr().Get()]
    index = {path: i for i, path in enumerate(joints)}
    parents = np.array([index.get(p.rsplit("/", 1)[0], -1) if "/" in p else -1 for p in joints], dtype=np.int64)
    skeleton = Skeleton(
        joint_names=[p.rsplit("/", 1)[-1] for p in joints],
        parents=parents,
        rest_world=_from_matrices(skel.GetBindTransformsAttr().Get()),
    )

    mesh = UsdGeom.Mesh(mesh_prim)
    faces = np.array(mesh.GetFaceVertexIndicesAttr().Get(), dtype=np.int32).reshape(-1, 3)
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    binding = UsdSkel.BindingAPI(mesh_prim)
    influences = binding.GetJointIndicesPrimvar().GetElementSize()
    landmark_points = np.array(get("landmarkPoints"), dtype=np.float64)
    return Body(
        vertices=np.array(mesh.GetPointsAttr().Get(Usd.TimeCode.Default()), dtype=np.float64),
        faces=faces,
        uv=np.array(st.Get(), dtype=np.float32),
        uv_faces=np.array(st.GetIndices(), dtype=np.int32).reshape(-1, 3),
        skeleton=skeleton,
        skin_joints=np.array(binding.GetJointIndicesPrimvar().Get(), dtype=np.int32).reshape(-1, influences),
        skin_weights=np.array(binding.GetJointWeightsPrimvar().Get(), dtype=np.float32).reshape(-1, influences),
        landmarks={str(n): landmark_points[i] for i, n in enumerate(get("landmarkNames"))},
        scalp=np.array(get("scalpVertices"), dtype=np.int32),
        measurements={str(n): float(v) for n, v in zip(get("measurementNames"), get("measurementValues"))},
        phenotypes={str(n): float(v) for n, v in zip(get("phenotypeNames"), get("phenotypeValues"))},
        spec=BodySpec(**json.loads(get("bodySpec"))),
    )

