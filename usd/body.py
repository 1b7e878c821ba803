"""The body layer (``body.usdc``) and reading a ``Body`` back from an avatar.

Layout under ``/Avatar`` (a SkelRoot binding ``skel:skeleton`` -> ``Skeleton`` for every skinned
prim below it, :func:`tailor_warp.usd.skinned.bind_skeleton`):

- ``Skeleton``: joints as USD joint paths (``root/pelvis_L/...``), ``bindTransforms`` (rest world)
  and ``restTransforms`` (rest local). No ``skel:animationSource`` is bound, so the skeleton rests
  until a shot binds an animation on the SkelRoot or on the Skeleton (a binding here would be the
  strongest opinion and silently win over any a referencing shot makes). ``Skeleton/RestPose``, a
  SkelAnimation holding the rest pose, stays available, unbound, as a starting point to pose from.
- ``Body``: the skinned Mesh (joint indices and weights, ``geomBindTransform`` identity),
  face-varying ``st``, vertex normals, bound to ``Looks/Skin`` (``Looks`` is a Scope); purpose
  ``render``, with ``proxyPrim`` -> ``Proxy``; a collider of its own triangles (UsdPhysics, see
  :mod:`tailor_warp.usd.physics`).
- ``Proxy``: the body decimated to about :data:`PROXY_FACES` triangles (libigl's edge-collapse
  decimation), purpose ``proxy``, skinned with the weights of each vertex's birth vertex, so a
  viewer drawing proxies (a crowd, a layout) poses a light body with the same skeleton.
- ``Guides/Landmarks``: the body's landmarks as Points with purpose ``guide`` (drawn only when a
  viewer shows guides), each skinned like the body vertex nearest to it so it follows a pose.
- What USD has no schema for is stored as ``tailor:`` attributes on ``Body`` (landmarks,
  measurements, phenotypes, scalp vertices, the BodySpec as JSON), so ``read_body`` rebuilds the
  ``Body`` from the files alone.

Matrices: ``Body`` uses column vectors (translation in ``T[:3, 3]``), USD row vectors, so every
matrix is transposed at this boundary.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import igl
import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt
from scipy.spatial import cKDTree

from tailor_warp.errors import InputFileError
from tailor_warp.spec import BodySpec
from tailor_warp.types import Body, Skeleton
from tailor_warp.usd.materials import bind_material, define_preview_material
from tailor_warp.usd.physics import author_collider
from tailor_warp.usd.skinned import (
    SKELETON_PATH,
    author_skin,
    define_skinned_mesh,
    extent,
    read_skin,
    read_st,
    skinned_layer_stage,
)
from tailor_warp.usd.stage import AVATAR_PATH, open_stage, save_stage, set_tailor_attribute, tailor_attribute

REST_ANIMATION_PATH = f"{SKELETON_PATH}/RestPose"
BODY_PATH = f"{AVATAR_PATH}/Body"
PROXY_PATH = f"{AVATAR_PATH}/Proxy"
LANDMARKS_PATH = f"{AVATAR_PATH}/Guides/Landmarks"
LOOKS_PATH = f"{AVATAR_PATH}/Looks"
SKIN_MATERIAL_PATH = f"{LOOKS_PATH}/Skin"
SKIN_ROUGHNESS = 0.55
PROXY_FACES = 4000  # a fifth of the body's triangles at most: enough for the silhouette, light for a crowd
PROXY_COLOR = (0.8, 0.62, 0.52)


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


def rest_local_transforms(skeleton: Skeleton) -> Vt.Matrix4dArray:
    """The skeleton's rest transforms relative to each parent, as USD's own UsdSkel computes them from the world ones."""
    topology = UsdSkel.Topology(joint_paths(skeleton))
    return UsdSkel.ComputeJointLocalTransforms(topology, _matrices(skeleton.rest_world), Gf.Matrix4d(1.0))


def body_stage(body: Body, albedo_rel_path: str) -> Usd.Stage:
    """The body layer as an in-memory stage (Y up, meters, ``/Avatar`` default prim)."""
    stage = skinned_layer_stage()

    skeleton = body.skeleton
    joints = joint_paths(skeleton)
    skel = UsdSkel.Skeleton.Define(stage, SKELETON_PATH)
    skel.CreateJointsAttr(joints)
    skel.CreateJointNamesAttr(skeleton.joint_names)
    skel.CreateBindTransformsAttr(_matrices(skeleton.rest_world))
    local = rest_local_transforms(skeleton)
    skel.CreateRestTransformsAttr(local)
    animation = UsdSkel.Animation.Define(stage, REST_ANIMATION_PATH)
    animation.CreateJointsAttr(joints)
    animation.SetTransforms(local, Usd.TimeCode.Default())

    mesh = define_skinned_mesh(stage, BODY_PATH, body.faces, body.skin_joints, body.skin_weights, vertices=body.vertices,
                               uv=body.uv, uv_faces=body.uv_faces)
    mesh.CreatePurposeAttr(UsdGeom.Tokens.render)
    UsdGeom.Scope.Define(stage, LOOKS_PATH)
    material = define_preview_material(stage, SKIN_MATERIAL_PATH, albedo_rel_path, roughness=SKIN_ROUGHNESS)
    bind_material(mesh.GetPrim(), material)
    author_collider(mesh.GetPrim())
    _author_body_data(mesh.GetPrim(), body)
    proxy = _define_proxy(stage, body)
    mesh.CreateProxyPrimRel().SetTargets([proxy.GetPath()])
    _define_landmarks(stage, body)
    return stage


def _define_proxy(stage: Usd.Stage, body: Body) -> UsdGeom.Mesh:
    """The decimated body, purpose proxy; each vertex keeps the skin weights of the body vertex it was born from."""
    _, faces, _, born = igl.decimate(body.vertices, body.faces.astype(np.int32), PROXY_FACES)
    # igl.decimate's vertices sit at collapsed-edge midpoints; the birth vertices' own positions keep the
    # proxy on the skin (within a few mm) and exactly where their weights belong.
    vertices = body.vertices[born]
    proxy = define_skinned_mesh(stage, PROXY_PATH, faces, body.skin_joints[born], body.skin_weights[born], vertices=vertices)
    proxy.CreatePurposeAttr(UsdGeom.Tokens.proxy)
    proxy.CreateDisplayColorPrimvar(UsdGeom.Tokens.constant).Set(Vt.Vec3fArray([Gf.Vec3f(*PROXY_COLOR)]))
    return proxy


def _define_landmarks(stage: Usd.Stage, body: Body) -> UsdGeom.Points:
    names = list(body.landmarks)
    points = np.array([body.landmarks[n] for n in names], dtype=np.float64)
    nearest = cKDTree(body.vertices).query(points)[1]
    UsdGeom.Scope.Define(stage, f"{AVATAR_PATH}/Guides")
    landmarks = UsdGeom.Points.Define(stage, LANDMARKS_PATH)
    landmarks.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points.astype(np.float32)))
    landmarks.CreateExtentAttr(extent(points))
    landmarks.CreateWidthsAttr(Vt.FloatArray([0.02] * len(names)))
    landmarks.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
    landmarks.CreatePurposeAttr(UsdGeom.Tokens.guide)
    landmarks.GetPrim().CreateAttribute("tailor:landmarkNames", Sdf.ValueTypeNames.TokenArray, custom=True).Set(names)
    author_skin(landmarks.GetPrim(), body.skin_joints[nearest], body.skin_weights[nearest])
    return landmarks


def define_pose_animation(stage: Usd.Stage, path: Sdf.Path | str, skeleton: Skeleton,
                          rotations: np.ndarray, time: float | None = None) -> UsdSkel.Animation:
    """A SkelAnimation at ``path`` holding the pose of per-joint local ``rotations`` (J, 3, 3) at ``time``.

    Each joint's transform is its rest local transform times its rotation (the convention of
    :func:`tailor_warp.posing.pose_skeleton`), so binding it poses the avatar as our own
    skinning would. ``time`` None authors the default value; defining it again at other times
    adds time samples (the key poses of a motion).
    """
    local = _from_matrices(rest_local_transforms(skeleton))
    local[:, :3, :3] = local[:, :3, :3] @ np.asarray(rotations, dtype=np.float64)
    animation = UsdSkel.Animation.Define(stage, Sdf.Path(str(path)))
    animation.CreateJointsAttr(joint_paths(skeleton))
    animation.SetTransforms(_matrices(local), Usd.TimeCode.Default() if time is None else Usd.TimeCode(time))
    return animation


def _author_body_data(prim: Usd.Prim, body: Body) -> None:
    attr = functools.partial(set_tailor_attribute, prim)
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
    """Write the body layer at ``path`` atomically (``.usdc`` crate or ``.usda`` text by its suffix); the albedo path is relative to it."""
    return save_stage(body_stage(body, albedo_rel_path), path)


def read_body(avatar_usda_path: Path | str) -> Body:
    """The ``Body`` stored in an avatar (``avatar.usda`` or its body layer) written by ``write_avatar``."""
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
    uv, uv_faces = read_st(mesh)
    skin_joints, skin_weights = read_skin(mesh_prim)
    landmark_points = np.array(get("landmarkPoints"), dtype=np.float64)
    return Body(
        vertices=np.array(mesh.GetPointsAttr().Get(Usd.TimeCode.Default()), dtype=np.float64),
        faces=faces,
        uv=uv,
        uv_faces=uv_faces,
        skeleton=skeleton,
        skin_joints=skin_joints,
        skin_weights=skin_weights,
        landmarks={str(n): landmark_points[i] for i, n in enumerate(get("landmarkNames"))},
        scalp=np.array(get("scalpVertices"), dtype=np.int32),
        measurements={str(n): float(v) for n, v in zip(get("measurementNames"), get("measurementValues"))},
        phenotypes={str(n): float(v) for n, v in zip(get("phenotypeNames"), get("phenotypeValues"))},
        spec=BodySpec(**json.loads(get("bodySpec"))),
    )

