"""``tailor export AVATAR --glb FILE``: the GLB read back with pygltflib (not the trimesh that wrote
it) holds the USD's meshes point for point and triangle for triangle, its texture coordinates, the
albedo pixels, and the hair strands as line primitives."""

from __future__ import annotations

import io

import numpy as np
import pytest
from scipy.spatial import cKDTree

from tailor_warp.cli import main

pygltflib = pytest.importorskip("pygltflib")

COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


@pytest.fixture(scope="module")
def avatar(tmp_path_factory):
    """A body, a t-shirt with a painted albedo and a hair layer of three strands."""
    from pxr import Sdf, UsdGeom, Vt

    from tailor_warp.body import build_body, write_avatar
    from tailor_warp.garments import build_garment
    from tailor_warp.usd.garment import write_garment_layer
    from tailor_warp.usd.materials import write_albedo
    from tailor_warp.usd.stage import add_sublayer, new_layer_stage, save_stage

    body = build_body()
    folder = tmp_path_factory.mktemp("avatar")
    path = write_avatar(folder, body)
    (folder / "garments" / "textures").mkdir(parents=True)
    write_albedo(folder / "garments" / "textures" / "tshirt_albedo.jpg", np.random.default_rng(0).random((8, 16, 3)))
    write_garment_layer(path, build_garment("tshirt", body, edge_length=0.05), color=(0.9, 0.1, 0.1))

    stage = new_layer_stage()
    curves = UsdGeom.BasisCurves.Define(stage, "/Avatar/Hair/bob")
    strands = np.random.default_rng(1).normal(size=(3 * 4, 3)).astype(np.float32) * 0.05 + [0, 1.7, 0]
    curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(strands))
    curves.CreateCurveVertexCountsAttr([4, 4, 4])
    curves.CreateTypeAttr(UsdGeom.Tokens.cubic)
    curves.CreateBasisAttr(UsdGeom.Tokens.catmullRom)
    curves.CreateDisplayColorPrimvar().Set([(0.5, 0.25, 0.0)])
    save_stage(stage, folder / "hair.usda")
    add_sublayer(path, "./hair.usda")
    assert Sdf.Layer.FindOrOpen(str(path))
    return path, strands.astype(np.float64)


def _accessor(gltf, blob: bytes, index: int) -> np.ndarray:
    accessor = gltf.accessors[index]
    view = gltf.bufferViews[accessor.bufferView]
    width = WIDTHS[accessor.type]
    dtype = np.dtype(COMPONENTS[accessor.componentType])
    start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
    data = np.frombuffer(blob, dtype=dtype, count=accessor.count * width, offset=start)
    return data.reshape(accessor.count, width) if width > 1 else data


def _primitives(gltf, blob: bytes) -> dict[str, object]:
    """Node name -> its mesh's first primitive."""
    return {node.name: gltf.meshes[node.mesh].primitives[0] for node in gltf.nodes if node.mesh is not None}


def _usd_mesh(avatar_usda, prim_path):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(avatar_usda))  # held: a prim of a collected stage is invalid
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(prim_path))
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    faces = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    return np.asarray(mesh.GetPointsAttr().Get(), dtype=np.float64), faces, np.asarray(st.Get()), np.asarray(st.GetIndices()).reshape(-1, 3)


def test_glb_holds_the_usd_meshes_uvs_texture_and_hair(avatar, tmp_path):
    from PIL import Image

    path, strands = avatar
    out = tmp_path / "avatar.glb"
    assert main(["export", str(path.parent), "--glb", str(out)]) == 0
    gltf = pygltflib.GLTF2().load(str(out))
    blob = gltf.binary_blob()
    primitives = _primitives(gltf, blob)
    assert sorted(primitives) == ["Body", "Hair_bob", "tshirt"]

    for name, prim_path in (("Body", "/Avatar/Body"), ("tshirt", "/Avatar/Garments/tshirt")):
        points, faces, st, st_faces = _usd_mesh(path, prim_path)
        primitive = primitives[name]
        assert primitive.mode in (None, 4)  # triangles
        positions = _accessor(gltf, blob, primitive.attributes.POSITION).astype(np.float64)
        triangles = _accessor(gltf, blob, primitive.indices).reshape(-1, 3)
        uv = _accessor(gltf, blob, primitive.attributes.TEXCOORD_0)
        # every GLB vertex is a USD point and every USD point is in the GLB (float32 both sides)
        assert cKDTree(points).query(positions)[0].max() < 1e-6 and cKDTree(positions).query(points)[0].max() < 1e-6
        # the same triangles, corner for corner, and each corner's texture coordinate (glTF's v runs down)
        assert len(triangles) == len(faces)
        np.testing.assert_allclose(positions[triangles], points[faces], atol=1e-6)
        np.testing.assert_allclose(uv[triangles][..., 0], st[st_faces][..., 0], atol=1e-6)
        np.testing.assert_allclose(1.0 - uv[triangles][..., 1], st[st_faces][..., 1], atol=1e-6)

    def albedo(name: str) -> np.ndarray:
        material = gltf.materials[primitives[name].material]
        image = gltf.images[gltf.textures[material.pbrMetallicRoughness.baseColorTexture.index].source]
        view = gltf.bufferViews[image.bufferView]
        return np.asarray(Image.open(io.BytesIO(blob[view.byteOffset:view.byteOffset + view.byteLength])).convert("RGB"))

    assert gltf.materials[primitives["tshirt"].material].doubleSided
    painted = np.asarray(Image.open(path.parent / "garments" / "textures" / "tshirt_albedo.jpg").convert("RGB"))
    assert painted.std() > 30  # the painted noise, not the plain colour
    np.testing.assert_array_equal(albedo("tshirt"), painted)
    np.testing.assert_array_equal(albedo("Body"), np.asarray(Image.open(path.parent / "textures" / "body_albedo.jpg").convert("RGB")))

    hair = primitives["Hair_bob"]
    assert hair.mode == 1  # LINES: one segment per pair of neighbouring control points
    colors = _accessor(gltf, blob, hair.attributes.COLOR_0)
    assert (colors[:, :3] == [128, 64, 0]).all()  # the groom's displayColor, as 8-bit RGB
    segments = _accessor(gltf, blob, hair.attributes.POSITION).astype(np.float64).reshape(-1, 2, 3)
    expected = np.concatenate([np.stack([s[:-1], s[1:]], axis=1) for s in np.split(strands, 3)])
    np.testing.assert_allclose(np.sort(segments.reshape(len(segments), -1), axis=0),
                               np.sort(expected.reshape(len(expected), -1), axis=0), atol=1e-6)


def test_export_bad_input(tmp_path, avatar, capsys):
    path = avatar[0]
    assert main(["export", str(path), "--glb", str(tmp_path / "avatar.gltf")]) == 2
    assert "does not end in .glb" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "nowhere"), "--glb", str(tmp_path / "a.glb")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "a.glb").exists()
