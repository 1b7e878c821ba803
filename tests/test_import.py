"""Import of users' garments: the files are written here by hand (OBJ text, pxr for USD, trimesh
for GLB), so what the importer must detect (units, up axis, quads, missing UVs, components) is
known independently of it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from tailor_warp.errors import InvalidMeshError

SEGMENTS, ROWS = 24, 10


def tube(radius=0.19, height=0.5, bottom=0.95, center_x=0.0):
    """A quad tube around the torso: (vertices (N, 3) in meters, Y up, quads (Q, 4) 0-based)."""
    a = 2 * np.pi * np.arange(SEGMENTS) / SEGMENTS
    rings = [np.stack([center_x + radius * np.cos(a), np.full(SEGMENTS, bottom + height * i / ROWS), 0.02 + radius * np.sin(a)], axis=1)
             for i in range(ROWS + 1)]
    i, j = np.meshgrid(np.arange(ROWS), np.arange(SEGMENTS), indexing="ij")
    quads = np.stack([i * SEGMENTS + j, i * SEGMENTS + (j + 1) % SEGMENTS, (i + 1) * SEGMENTS + (j + 1) % SEGMENTS, (i + 1) * SEGMENTS + j], axis=-1)
    return np.concatenate(rings), quads.reshape(-1, 4)


def write_obj(path, vertices, polygons, uv=None):
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    if uv is not None:
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv]
        lines += ["f " + " ".join(f"{k + 1}/{k + 1}" for k in poly) for poly in polygons]
    else:
        lines += ["f " + " ".join(str(k + 1) for k in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def body():
    from tailor_warp.body import build_body

    return build_body()


def assert_usable(garment, body, quads: int | None = None):
    from tailor_warp.kernels import body_mesh, signed_distance

    assert garment.faces.shape[1] == 3 and len(garment.faces) > 0
    if quads is not None:
        assert len(garment.faces) == 2 * quads
    assert garment.uv_faces.shape == garment.faces.shape and np.isfinite(garment.uv).all()
    assert np.allclose(garment.skin_weights.sum(axis=1), 1.0, atol=1e-5)
    # worn on the torso: upright (half a meter tall, as written), around the body's axis, outside it
    extent = garment.vertices.max(axis=0) - garment.vertices.min(axis=0)
    assert extent[1] == pytest.approx(0.5, abs=0.02)
    assert abs(garment.vertices[:, 0].mean()) < 0.05
    lo, hi = garment.vertices[:, 1].min(), garment.vertices[:, 1].max()
    assert body.measurements["knee_height"] < lo and hi < body.measurements["shoulder_height"] + 0.1
    assert signed_distance(garment.vertices, body_mesh(body.vertices, body.faces, sign="winding")).min() >= -0.002


def test_obj_with_quads_and_uvs(body, tmp_path):
    from tailor_warp.garments import import_garment

    v, quads = tube()
    uv = np.stack([np.arange(len(v)) % SEGMENTS / SEGMENTS, np.arange(len(v)) // SEGMENTS / ROWS], axis=1)
    garment = import_garment(write_obj(tmp_path / "quads.obj", v, quads, uv), body, "quads", category="upper")
    assert_usable(garment, body, quads=len(quads))
    assert garment.category == "upper"
    assert set(garment.boundaries) == {"neck", "hem"}  # a tube's top and bottom openings


def test_y_up_file_in_centimetres_without_uvs(body, tmp_path):
    from tailor_warp.garments import import_garment

    v, quads = tube()
    garment = import_garment(write_obj(tmp_path / "cm.obj", v * 100.0, quads), body, "cm")
    assert_usable(garment, body, quads=len(quads))
    assert garment.uv.min() >= 0.0 and garment.uv.max() <= 1.0  # unwrapped by xatlas


def test_z_up_file(body, tmp_path):
    from tailor_warp.garments import import_garment

    v, quads = tube()
    z_up = np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)  # Blender's frame: Z up, front -Y
    garment = import_garment(write_obj(tmp_path / "zup.obj", z_up, quads), body, "zup", category="upper")
    assert_usable(garment, body, quads=len(quads))


def test_usd_z_up_in_centimetres(body, tmp_path):
    from pxr import Usd, UsdGeom

    from tailor_warp.garments import import_garment

    v, quads = tube()
    stage = Usd.Stage.CreateNew(str(tmp_path / "g.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    mesh = UsdGeom.Mesh.Define(stage, "/Garment")
    mesh.CreatePointsAttr([tuple(p) for p in np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1) * 100.0])
    mesh.CreateFaceVertexCountsAttr([4] * len(quads))
    mesh.CreateFaceVertexIndicesAttr(quads.ravel().tolist())
    stage.Save()
    assert_usable(import_garment(tmp_path / "g.usda", body, "usd", category="upper"), body, quads=len(quads))


def test_glb_two_components_kept_and_a_speck_dropped(body, tmp_path, caplog):
    import trimesh

    from tailor_warp.garments import import_garment

    v, quads = tube()
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    second, second_q = tube(radius=0.06, height=0.2, bottom=1.1, center_x=0.45)
    speck = np.array([[0.0, 1.2, 0.3], [0.001, 1.2, 0.3], [0.0, 1.201, 0.3]])
    vertices = np.concatenate([v, second, speck])
    faces = np.concatenate([tris, np.concatenate([second_q[:, [0, 1, 2]], second_q[:, [0, 2, 3]]]) + len(v),
                            np.array([[0, 1, 2]]) + len(v) + len(second),
                            tris[:5]])  # five duplicate faces
    path = tmp_path / "two.glb"
    trimesh.Trimesh(vertices, faces, process=False).export(path)
    with caplog.at_level("WARNING"):
        garment = import_garment(path, body, "two", category="upper")
    assert len(garment.faces) == len(tris) + 2 * len(second_q)
    assert len(garment.panels) == 2
    text = caplog.text
    assert "dropped 1 tiny components" in text and "kept 2 separate components" in text and "duplicate" in text


def test_library_round_trip_onto_another_body(body, tmp_path):
    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment, import_garment, list_templates
    from tailor_warp.kernels import body_mesh, signed_distance
    from tailor_warp.spec import BodySpec

    v, quads = tube()
    library = tmp_path / "lib"
    import_garment(write_obj(tmp_path / "t.obj", v, quads), body, "my_tube", category="upper", library_dir=library)
    assert "my_tube" in [t.name for t in list_templates([library])]
    other = build_body(BodySpec(phenotypes={"weight": 0.9, "gender": 1.0}))
    garment = build_garment("my_tube", other, library_dirs=[library])
    assert garment.template == "my_tube" and garment.category == "upper"
    assert signed_distance(garment.vertices, body_mesh(other.vertices, other.faces, sign="winding")).min() >= -0.002


def test_library_entry_without_its_import_body_asks_for_a_reimport(body, tmp_path):
    from tailor_warp.errors import InputFileError
    from tailor_warp.garments import build_garment, import_garment

    v, quads = tube()
    library = tmp_path / "lib"
    import_garment(write_obj(tmp_path / "t.obj", v, quads), body, "my_tube", category="upper", library_dir=library)
    with np.load(library / "my_tube.npz") as data:  # the entry as libraries stored it before 2026-12-21
        arrays = {k: data[k] for k in data.files if k != "body_vertices"}
    np.savez_compressed(library / "my_tube.npz", **arrays)
    with pytest.raises(InputFileError, match="import body's vertices.*tailor templates import"):
        build_garment("my_tube", body, library_dirs=[library])


def _tailor(*args):
    return subprocess.run([sys.executable, "-m", "tailor_warp.cli", *args], check=False, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("content", [b"", b"this is not a mesh\nat all\n"])
def test_unusable_files_fail_with_exit_2(content, tmp_path):
    path = tmp_path / "bad.obj"
    path.write_bytes(content)
    result = _tailor("templates", "import", str(path), "--name", "bad", "--category", "upper", "--library", str(tmp_path / "lib"))
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "bad.obj" in result.stderr


def test_read_mesh_errors_name_the_file(tmp_path):
    from tailor_warp.garments.importer import read_mesh

    (tmp_path / "x.txt").write_text("v 0 0 0\n")
    with pytest.raises(InvalidMeshError, match="x.txt"):
        read_mesh(tmp_path / "x.txt")


def test_generate_wears_a_library_garment(body, tmp_path):
    from tailor_warp.garments import import_garment
    from tailor_warp.pipeline import GenerateSettings, generate
    from tailor_warp.spec import AvatarSpec, BodySpec, GarmentSpec
    from tailor_warp.usd.stage import validation_errors

    v, quads = tube()
    library = tmp_path / "lib"
    import_garment(write_obj(tmp_path / "t.obj", v, quads), body, "my_tube", category="upper", library_dir=library)
    spec = AvatarSpec(prompt="", body=BodySpec(), garments=[GarmentSpec("upper", "my_tube", fit={"length": "hip"})])
    settings = GenerateSettings(libraries=(str(library),), cache_dir=str(tmp_path / "cache"), fit_iterations=5,
                                fit_samples=2000, sim_frames=55, settle=False, previews=False, progress=False)
    summary = generate(spec, tmp_path / "out", settings=settings)
    layer = tmp_path / "out" / "garments" / "my_tube.usdc"
    assert layer.exists()
    assert list(summary["fit"]) == ["my_tube"] and summary["fit"]["my_tube"]["template"] == "my_tube"
    assert validation_errors(str(tmp_path / "out" / "avatar.usda")) == []
