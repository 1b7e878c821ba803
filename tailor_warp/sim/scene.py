"""A built Newton model kept across drapes of the same meshes, its positions and rest shapes replaced in place.

The settle drapes the same garments several times, each time on a pattern flattened again from the
last drape's shape (:func:`tailor_warp.sim.settle.settle`). Building the Newton model is most of a
drape's host time (Python lists through ``ModelBuilder``; figures in ``benchmarks/README.md``), and between
passes only the particles' positions and the arrays Style3D derives from the rest shape change. So the
next pass puts those into the model it has (computed by Newton's own ``style3d`` helpers, as
``add_cloth_mesh`` computes them) and builds the solver again, which re-runs its precompute.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.sim.drape import Cloth, DrapeSettings, body_friction, build_model, set_body_friction
from tailor_warp.sim.fabrics import Fabric

# the settings build_model reads but the friction (put in place); the others (frames, gravity ramp,
# iterations...) only steer a drape
MODEL_SETTINGS = ("solver", "contact_ke", "contact_kd", "particle_radius")


@dataclass
class Scene:
    """A finalized model of ``body`` and cloths of ``faces`` (in order), built with ``settings`` on ``device``."""

    model: object
    body_mesh: object
    body_vertices: np.ndarray
    body_faces: np.ndarray
    faces: list[np.ndarray]
    fabrics: list[Fabric]
    membrane_scales: list[np.ndarray]
    settings: tuple
    device: str


def _model_settings(settings: DrapeSettings) -> tuple:
    return tuple(getattr(settings, name) for name in MODEL_SETTINGS)


class SceneCache:
    """The last model built, given back with new positions and rest shapes for the same meshes."""

    def __init__(self) -> None:
        self.scene: Scene | None = None

    def model_for(self, body_vertices: np.ndarray, body_faces: np.ndarray, cloths: list[Cloth], settings: DrapeSettings,
                  device: str) -> tuple[object, object]:
        """(model, body mesh) of ``cloths`` on the body: the kept model with their positions, rest shapes and
        body friction put in where it holds the same meshes, fabrics (waistbands too) and body under the same model settings
        (Style3D, every cloth with a pattern, no degenerate pattern triangle, which Newton would drop); else a
        new build."""
        scene = self.scene
        if scene is not None and _same_meshes(scene, body_vertices, body_faces, cloths, settings, device) \
                and _rest_in_place(scene, cloths):
            set_body_friction(scene.model, body_friction(cloths, settings))
            return scene.model, scene.body_mesh
        model, body_mesh = build_model(body_vertices, body_faces, cloths, settings, device)
        self.scene = Scene(model, body_mesh, np.array(body_vertices, copy=True), np.array(body_faces, copy=True),
                           [np.array(c.faces, copy=True) for c in cloths], [c.fabric for c in cloths],
                           [c.membrane_scale() for c in cloths], _model_settings(settings), device)
        return model, body_mesh


def _same_meshes(scene: Scene, body_vertices, body_faces, cloths: list[Cloth], settings: DrapeSettings, device: str) -> bool:
    return (settings.solver == "style3d" and scene.device == device and scene.settings == _model_settings(settings)
            and np.array_equal(scene.body_vertices, body_vertices) and np.array_equal(scene.body_faces, body_faces)
            and len(scene.faces) == len(cloths) and all(c.pattern is not None for c in cloths)
            and all(np.array_equal(f, c.faces) and fabric == c.fabric and np.array_equal(k, c.membrane_scale())
                    for f, fabric, k, c in zip(scene.faces, scene.fabrics, scene.membrane_scales, cloths)))


def _rest_in_place(scene: Scene, cloths: list[Cloth]) -> bool:
    """Put the cloths' positions and Style3D's rest data into the model; False (the model untouched) where
    a pattern triangle is degenerate or the bending edges would not be the model's."""
    from newton._src.solvers.style3d.cloth import _compute_edge_bending_data, _compute_panel_triangles

    model = scene.model
    if sum(len(c.faces) for c in cloths) != model.tri_count:
        return False  # the build dropped degenerate triangles: their rest data has no slot
    poses, areas, rest_area, cot, bend_ke = [], [], [], [], []
    mass = np.zeros(model.particle_count)
    edges = model.edge_indices.numpy()
    start, edge_start = 0, 0
    for cloth in cloths:
        faces = np.asarray(cloth.faces, dtype=np.int64)
        panel = np.asarray(cloth.rest_corners(), dtype=np.float64).reshape(-1, 2)  # as _add_style3d_cloth gives it
        corners = np.arange(3 * len(faces)).reshape(-1, 3)
        inv_d, area = _compute_panel_triangles(panel, corners)
        if (area <= 0.0).any():
            return False
        bend = cloth.fabric.bend
        local, ke, edge_area, edge_cot, _ = _compute_edge_bending_data(panel, corners, faces, wp.vec3(bend, bend, bend))
        ours = edges[edge_start : edge_start + len(local)]
        if len(ours) != len(local) or not np.array_equal(np.where(local >= 0, local + start, -1), ours):
            return False
        np.add.at(mass, start + faces, np.repeat(cloth.fabric.density * area / 3.0, 3).reshape(-1, 3))
        poses.append(inv_d)
        areas.append(area)
        rest_area += edge_area
        cot += edge_cot
        bend_ke += ke
        start += len(cloth.vertices)
        edge_start += len(local)
    if start != model.particle_count or edge_start != len(edges):
        return False
    model.particle_q.assign(np.concatenate([np.asarray(c.vertices, dtype=np.float32) for c in cloths]))
    model.particle_mass.assign(mass.astype(np.float32))
    model.particle_inv_mass.assign(np.divide(1.0, mass, out=np.zeros_like(mass), where=mass != 0.0).astype(np.float32))
    model.tri_poses.assign(np.concatenate(poses).astype(np.float32))
    model.tri_areas.assign(np.concatenate(areas).astype(np.float32))
    model.style3d.edge_rest_area.assign(np.asarray(rest_area, dtype=np.float32))
    model.style3d.edge_bending_cot.assign(np.asarray(cot, dtype=np.float32))
    properties = model.edge_bending_properties.numpy().copy()  # on the CPU numpy() is a view; on CUDA a copy
    properties[:, 0] = bend_ke
    model.edge_bending_properties.assign(properties)
    return True


__all__ = ["MODEL_SETTINGS", "Scene", "SceneCache"]
