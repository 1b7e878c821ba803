"""Texture files and the stage's glue: maps written as PNG or EXR and found again for the material,
and the diffusers backend's result (stubbed here: the real one is tests/test_texture_diffusion.py's)
refined into a full texture with its figures."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest

from tailor_warp.errors import InvalidParameterError
from tailor_warp.texture.stage import write_textures
from tailor_warp.usd.materials import existing_maps


def _maps(size: int = 16) -> dict[str, np.ndarray]:
    ramp = np.linspace(0.0, 1.0, size, dtype=np.float32)
    albedo = np.stack(np.broadcast_arrays(ramp[None, :], ramp[:, None], 0.5 * np.ones((size, size), np.float32)), axis=-1)
    return {"albedo": albedo, "normal": np.full((size, size, 3), (0.5, 0.5, 1.0), np.float32),
            "roughness": np.full((size, size), 0.3, np.float32)}


def test_exr_maps_keep_their_values_and_are_the_ones_wired(tmp_path):
    paths = write_textures(tmp_path, "shirt", _maps(), "exr")
    assert sorted(p.name for p in paths) == ["shirt_albedo.jpg", "shirt_normal.exr", "shirt_roughness.exr"]
    rough = np.asarray(oiio.ImageBuf(str(tmp_path / "shirt_roughness.exr")).get_pixels(oiio.FLOAT))
    np.testing.assert_allclose(rough, 0.3, atol=1e-3)  # half floats, not 8-bit steps
    albedo = np.asarray(oiio.ImageBuf(str(tmp_path / "shirt_albedo.jpg")).get_pixels(oiio.FLOAT))
    error = np.abs(albedo - _maps()["albedo"])  # JPEG: lossy, but not by more than a few 8-bit steps on a smooth ramp
    assert error.mean() < 2 / 255 and error.max() < 12 / 255, (error.mean() * 255, error.max() * 255)
    write_textures(tmp_path, "shirt", _maps(), "png")  # both formats present: EXR is preferred
    assert existing_maps(tmp_path, "shirt") == {"normal_rel_path": "./textures/shirt_normal.exr",
                                                "roughness_rel_path": "./textures/shirt_roughness.exr"}
    assert existing_maps(tmp_path, "trousers") == {}


def test_an_unknown_format_is_refused(tmp_path):
    with pytest.raises(InvalidParameterError, match="'tiff'"):
        write_textures(tmp_path, "shirt", _maps(), "tiff")


def test_the_diffusers_result_is_refined_and_reported(monkeypatch):
    """The backend's albedo has holes where no view looked; the stage fills them and states the coverage."""
    from test_texture_refine import tube_garment

    from tailor_warp.spec import GarmentSpec
    from tailor_warp.texture import diffusion
    from tailor_warp.texture.stage import texture_garments

    garment = tube_garment()
    prompts = []

    def painted(pipeline, v, f, t, tf, prompt, settings, symmetric, seed, occluders):
        prompts.append(prompt)
        size = settings.texture_size
        albedo = np.full((size, size, 3), 0.25, np.float32)
        weight = np.ones((size, size), np.float32)
        weight[: size // 2] = 0.0  # the top half of the layout unseen
        return diffusion.DiffusionTexture(albedo, weight, [], [None] * 6)

    monkeypatch.setattr(diffusion, "diffusion_texture", painted)
    monkeypatch.setattr("tailor_warp.texture.stage._diffusion_pipeline", lambda model_dir, device: object())
    spec = GarmentSpec("upper", "tshirt", texture_description="faded blue watercolour flowers")
    # refine_strength 0: no SDEdit pass (it would run the stand-in pipeline, which has nothing to run)
    (result,) = texture_garments([spec], [garment], backend="diffusers", model_dir="unused", device="cpu",
                                 diffusion=diffusion.DiffusionSettings(refine_strength=0.0))
    assert prompts == ["faded blue watercolour flowers"]
    assert result.figures["backend"] == "diffusers" and result.figures["views"] == 6
    assert result.figures["coverage"] == 1.0
    np.testing.assert_allclose(result.albedo.astype(np.float32) / 255.0, 0.25, atol=1 / 255)  # holes filled alike


def test_diffusers_without_a_model_folder_is_refused():
    from tailor_warp.texture.stage import texture_garments

    with pytest.raises(InvalidParameterError, match="--texture-model"):
        texture_garments([], [], backend="diffusers")
