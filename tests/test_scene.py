"""The settle's kept Newton model (``tailor_warp.sim.scene``): given new positions and rest shapes in
place, every array of it equals what Newton's own builder makes of the same cloths from scratch; it is
only given back for the same meshes, fabrics, body and model settings."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
import warp as wp

from tailor_warp.sim import fabric_named
from tailor_warp.sim.drape import Cloth, DrapeSettings, build_model
from tailor_warp.sim.scene import SceneCache

BODY = (np.array([[0.0, -50.0, 0.0], [1.0, -50.0, 0.0], [0.0, -50.0, 1.0]]), np.array([[0, 1, 2]]))
SETTINGS = DrapeSettings(frames=55)


def grid(count: int, spacing: float, name: str, fabric: str) -> Cloth:
    """A count x count sheet in the XY plane resting on its flat shape (its pattern)."""
    u, v = np.meshgrid(np.arange(count) * spacing, np.arange(count) * spacing, indexing="ij")
    vertices = np.column_stack([u.ravel(), v.ravel() + 1.0, np.zeros(u.size)])
    index = np.arange(count * count).reshape(count, count)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return Cloth(name, vertices, faces, fabric_named(fabric), pattern=vertices[faces][:, :, :2].copy())


def moved(cloth: Cloth, seed: int) -> Cloth:
    """The cloth elsewhere, on another pattern: positions jittered, the pattern stretched, sheared and jittered."""
    rng = np.random.default_rng(seed)
    pattern = cloth.pattern @ np.array([[1.04, 0.0], [0.07, 0.97]]) + rng.normal(scale=2e-4, size=cloth.pattern.shape)
    return replace(cloth, vertices=cloth.vertices + rng.normal(scale=3e-3, size=cloth.vertices.shape), pattern=pattern)


def arrays(model) -> dict[str, np.ndarray]:
    """Every warp array of the model and of its style3d attributes, by name."""
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # deprecated aliases are read too
        for owner, prefix in ((model, ""), (model.style3d, "style3d.")):
            for name in dir(owner):
                value = getattr(owner, name, None)
                if isinstance(value, wp.array):
                    out[prefix + name] = value.numpy()
    return out


def same(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype.kind == "f":  # float32 rounding, relative to each array's own scale (bending stiffness is 1e-5 N m)
        scale = float(np.nanmax(np.abs(b))) if b.size and np.isfinite(b).any() else 0.0
        return a.shape == b.shape and np.allclose(a, b, rtol=1e-5, atol=1e-6 * scale, equal_nan=True)
    return np.array_equal(a, b)


def test_a_kept_model_with_new_rest_shapes_equals_a_fresh_build():
    cloths = [grid(9, 0.02, "a", "cotton"), grid(6, 0.03, "b", "denim")]
    models = SceneCache()
    first, _ = models.model_for(*BODY, cloths, replace(SETTINGS, friction_scale=0.0), "cpu")  # as the settle's first pass
    again = [moved(c, seed) for seed, c in enumerate(cloths)]
    kept, _ = models.model_for(*BODY, again, replace(SETTINGS, gravity_ramp_frames=0), "cpu")
    assert kept is first  # the drape settings that only steer a drape, and the friction, do not force a build
    fresh_model = build_model(*BODY, again, SETTINGS, "cpu")[0]
    fresh, updated = arrays(fresh_model), arrays(kept)
    # the body friction is the fabrics' again (cotton 0.45, denim 0.5), not the first pass's 0
    assert kept.soft_contact_mu == pytest.approx(fresh_model.soft_contact_mu) == pytest.approx(0.475)
    np.testing.assert_allclose(updated["shape_material_mu"], 0.475, rtol=1e-6)
    assert updated.keys() == fresh.keys()
    # Newton's 3D rest angles and lengths come from the build's positions (Style3D reads neither: its membrane
    # rests on the pattern, its bending flat); shape_source_ptr holds the address of each build's own body mesh
    unread = {"edge_rest_angle", "edge_rest_length", "shape_source_ptr"}
    different = [name for name in fresh if name not in unread and not same(updated[name], fresh[name])]
    assert different == []
    # the rest shape did change: the kept model no longer holds its first build's rest data
    assert not np.allclose(updated["tri_poses"], arrays(build_model(*BODY, cloths, SETTINGS, "cpu")[0])["tri_poses"])


@pytest.mark.parametrize("change", ["faces", "fabric", "waistband", "body", "contact", "degenerate", "vbd"])
def test_a_kept_model_is_not_given_back_for_other_meshes(change):
    cloth = grid(7, 0.02, "a", "cotton")
    body, settings = BODY, SETTINGS
    models = SceneCache()
    first, _ = models.model_for(*body, [cloth], settings, "cpu")
    if change == "faces":
        cloth = replace(cloth, faces=cloth.faces[:-1], pattern=cloth.pattern[:-1])
    elif change == "fabric":
        cloth = replace(cloth, fabric=fabric_named("silk"))
    elif change == "waistband":
        cloth = replace(cloth, interfaced=np.arange(len(cloth.faces)) < 10)
    elif change == "body":
        body = (body[0] + [0.0, 0.01, 0.0], body[1])
    elif change == "contact":
        settings = replace(settings, contact_ke=2.0 * settings.contact_ke)
    elif change == "degenerate":
        pattern = cloth.pattern.copy()
        pattern[0, 2] = pattern[0, 1]  # a pattern triangle of no area: Newton's build drops it
        cloth = replace(cloth, pattern=pattern)
    else:
        settings = replace(settings, solver="vbd")
    again, _ = models.model_for(*body, [cloth], settings, "cpu")
    assert again is not first


def test_interfaced_triangles_get_the_interfacing_stiffness_in_both_solvers():
    """Style3D's per-triangle membrane (stretch, stretch, shear) and VBD's Lame parameters of an
    isotropic sheet (mu = E / (2 (1 + nu)), lambda = E nu / (1 - nu^2), nu = 0.3) for a chiffon
    sheet whose first 10 triangles are a waistband: those at the interfacing's 2e4 N/m, with the
    shear scaled as the stretch, the rest at chiffon's 1.5e3 N/m and 15 N/m."""
    cloth = replace(grid(7, 0.02, "a", "chiffon"), interfaced=np.arange(72) < 10)
    style3d = build_model(*BODY, [cloth], SETTINGS, "cpu")[0].style3d.tri_aniso_ke.numpy()
    factor = 2.0e4 / 1.5e3
    np.testing.assert_allclose(style3d[:10], [[2.0e4, 2.0e4, 15.0 * factor]] * 10, rtol=1e-6)
    np.testing.assert_allclose(style3d[10:], [[1.5e3, 1.5e3, 15.0]] * 62, rtol=1e-6)
    vbd = build_model(*BODY, [cloth], replace(SETTINGS, solver="vbd"), "cpu")[0].tri_materials.numpy()
    for rows, stretch in ((slice(0, 10), 2.0e4), (slice(10, None), 1.5e3)):
        np.testing.assert_allclose(vbd[rows, 0], stretch / 2.6, rtol=1e-5)
        np.testing.assert_allclose(vbd[rows, 1], stretch * 0.3 / 0.91, rtol=1e-5)
    # a fabric stiffer than the interfacing keeps its own stiffness
    leather = build_model(*BODY, [replace(cloth, fabric=fabric_named("leather"))], SETTINGS, "cpu")[0].style3d.tri_aniso_ke.numpy()
    np.testing.assert_allclose(leather[:, 0], 4.0e4, rtol=1e-6)
