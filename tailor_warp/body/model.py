"""The Anny model, built once per process, and its rest pose converted into our frame.

Anny is Z up, faces -Y, with the body's left (MakeHuman's ``.L`` bones) at +X. Our frame is Y up,
facing +Z, left still at +X: one proper rotation ``x -> x, y -> z, z -> -y`` (90 degrees about X)
followed by a vertical shift that puts the soles on y = 0. This module is the only place that
knows about Anny's frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

# Anny (x, y, z) -> ours (x, z, -y): Z up / facing -Y becomes Y up / facing +Z.
ANNY_TO_OURS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class AnnyTopology:
    """What does not change between bodies: mesh connectivity, UVs, rig and skin weights."""

    faces: np.ndarray  # (F, 3) int32
    uv: np.ndarray  # (T, 2) float32
    uv_faces: np.ndarray  # (F, 3) int32
    joint_names: list[str]  # USD-safe names (see joint_name)
    parents: np.ndarray  # (J,) int
    skin_joints: np.ndarray  # (V, K) int32, strongest influence first
    skin_weights: np.ndarray  # (V, K) float32, rows sum to 1
    local_change_labels: list[str]


def joint_name(anny_label: str) -> str:
    """Anny's bone label as a USD-safe identifier: ``upperarm01.L`` -> ``upperarm01_L``.

    USD joint tokens are prim paths, where ``.`` separates a property and ``-`` is not allowed.
    """
    return anny_label.replace(".", "_").replace("-", "_")


@functools.cache
def anny_model():
    """The Anny model with every phenotype and the default local changes (built once, then cached).

    ``phenotype_blendshapes="original"`` keeps Anny's blendshapes as loaded: the compact basis
    would be a second, slower cold build, and a body costs one small matrix product either way.
    Skinning is ours (``tailor_warp.posing``); Anny's plain-torch ``lbs`` is named only so
    that Anny does not start Warp. Anny's cache messages are debug detail, not user output.
    """
    import logging

    import anny

    logging.getLogger("anny").setLevel(logging.WARNING)
    return anny.Anny(phenotypes="all", local_changes="default", phenotype_blendshapes="original", skinning_method="lbs")


@functools.cache
def anny_topology() -> AnnyTopology:
    """The fixed part of every body, read from the model once."""
    model = anny_model()
    faces = model.faces.numpy()
    if faces.shape[1] != 3:  # the "anny" topology is triangulated; keep it that way if it changes
        faces = model.get_triangular_faces().numpy()
    weights = model.vertex_bone_weights.numpy()
    indices = model.vertex_bone_indices.numpy()
    order = np.argsort(-weights, axis=1, kind="stable")
    weights = np.take_along_axis(weights, order, axis=1)
    indices = np.take_along_axis(indices, order, axis=1)
    weights = weights / weights.sum(axis=1, keepdims=True)
    return AnnyTopology(
        faces=faces.astype(np.int32),
        uv=model.texture_coordinates.numpy().astype(np.float32),
        uv_faces=model.face_texture_coordinate_indices.numpy().astype(np.int32),
        joint_names=[joint_name(label) for label in model.bone_labels],
        parents=np.asarray(model.bone_parents, dtype=np.int64),
        skin_joints=np.where(weights > 0, indices, 0).astype(np.int32),
        skin_weights=weights.astype(np.float32),
        local_change_labels=list(model.local_change_labels),
    )


def blendshape_coefficients(phenotypes: dict[str, float], local_changes: dict[str, float]):
    """Anny's blendshape coefficients (1, N) for a full phenotype dictionary and local changes."""
    import torch

    with torch.no_grad():
        return anny_model().get_phenotype_blendshape_coefficients(**phenotypes, local_changes=local_changes)


def rest_up_coordinates(phenotypes: dict[str, float], local_changes: dict[str, float]) -> np.ndarray:
    """The up coordinate (V,) of every rest vertex; only Anny's vertical component is formed."""
    import torch

    model = anny_model()
    coeffs = blendshape_coefficients(phenotypes, local_changes)
    with torch.no_grad():
        up = model.template_vertices[:, 2] + torch.einsum("n,nv->v", coeffs[0], model.blendshapes[:, :, 2])
    return up.numpy()


def rest_pose(phenotypes: dict[str, float], local_changes: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Rest vertices (V, 3) and joint world transforms (J, 4, 4) in our frame, soles on y = 0."""
    import torch

    model = anny_model()
    coeffs = blendshape_coefficients(phenotypes, local_changes)
    with torch.no_grad():
        rest = model.get_rest_model(coeffs)
    vertices = rest["rest_vertices"][0].numpy() @ ANNY_TO_OURS.T
    joints = rest["rest_bone_poses"][0].numpy().copy()
    joints[:, :3, :] = np.einsum("ij,kjl->kil", ANNY_TO_OURS, joints[:, :3, :])
    floor = vertices[:, 1].min()
    vertices[:, 1] -= floor
    joints[:, 1, 3] -= floor
    return vertices, joints
