"""The diffusers texture backend on tiny random SDXL + ControlNet models built here from configs (no
downloads): the symmetric local attention bias against an independent distance computation and its
mirror symmetry, the attention processor against diffusers' own and an explicit softmax, the DDIM
update against diffusers' scheduler, and the synchronized loop end to end (UV coverage, agreeing views,
SDEdit refinement, save/load round trip)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from scipy.spatial.distance import cdist

from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.texture.diffusion_attention import (
    MIRROR,
    LocalAttentionSettings,
    SymmetricLocalAttnProcessor,
    local_attention_bias,
    set_symmetric_local_attention,
    token_grid,
)

# --- symmetric local attention --------------------------------------------------------------------


def _expected_bias(p, on, strength, radius, w):
    k = lambda d: np.exp(-(d**2) / (2 * radius**2))
    b = strength * (k(cdist(p, p)) + w * k(cdist(p, p * MIRROR)))
    return b * np.outer(on, on)


def test_bias_matches_distance_formula_and_is_symmetric_under_mirroring():
    rng = np.random.default_rng(0)
    p = rng.uniform(-0.2, 0.2, size=(60, 3))
    on = rng.random(60) > 0.2
    for w in (0.0, 0.5, 1.0):
        bias = local_attention_bias(p, on, 2.0, 0.05, w).numpy()
        np.testing.assert_allclose(bias, _expected_bias(p, on, 2.0, 0.05, w), atol=2e-5)
        # the bias of the mirrored scene is the bias of the scene, and b(i, j) = b(j, i)
        np.testing.assert_allclose(local_attention_bias(p * MIRROR, on, 2.0, 0.05, w).numpy(), bias, atol=2e-5)
        np.testing.assert_allclose(bias, bias.T, atol=2e-5)
        assert np.all(bias[~on] == 0) and np.all(bias[:, ~on] == 0)


def test_symmetric_term_makes_a_key_and_its_mirror_image_equal():
    # tokens 0..29 on the right half, tokens 30..59 their mirror images on the left
    rng = np.random.default_rng(1)
    right = rng.uniform([0.02, 0.0, -0.1], [0.2, 0.3, 0.1], size=(30, 3))
    p = np.concatenate([right, right * MIRROR])
    on = np.ones(60, dtype=bool)
    full = local_attention_bias(p, on, 2.0, 0.05, 1.0).numpy()
    np.testing.assert_allclose(full[:, :30], full[:, 30:], atol=2e-5)  # a key and its mirror image weigh the same
    plain = local_attention_bias(p, on, 2.0, 0.05, 0.0).numpy()
    assert np.abs(plain[:30, :30] - plain[:30, 30:]).max() > 0.5  # without the mirrored term they do not
    # the mirrored pair (i', j') gets the bias of (i, j)
    pair = np.r_[30:60, 0:30]
    np.testing.assert_allclose(plain[np.ix_(pair, pair)], plain, atol=2e-5)


def test_token_grid_pools_covered_pixels():
    mask = np.zeros((4, 4), dtype=bool)
    mask[0, 0] = mask[0, 1] = mask[1, 0] = True  # 3 of the first block's 4 pixels
    mask[2, 2] = True  # 1 of the last block's 4 pixels
    positions = np.arange(48, dtype=np.float32).reshape(4, 4, 3)
    points, seen = token_grid(positions, mask, 2, 2)
    assert seen.tolist() == [True, False, False, False]
    np.testing.assert_allclose(points[0], positions[[0, 0, 1], [0, 1, 0]].mean(axis=0))
    with pytest.raises(InvalidParameterError, match="cannot be pooled"):
        token_grid(positions, mask, 3, 3)


def _attention_layer():
    from tailor_warp.diffusers_import import import_diffusers

    import_diffusers("this test")
    from diffusers.models.attention_processor import Attention

    torch.manual_seed(0)
    return Attention(query_dim=16, heads=2, dim_head=8).eval()


def test_processor_is_joint_attention_plus_the_bias():
    from diffusers.models.attention_processor import AttnProcessor2_0

    attn = _attention_layer()
    views, groups, length = 3, 2, 5
    x = torch.randn(groups * views, length, 16)
    with torch.no_grad():
        # no bias for this resolution: each view on its own, as diffusers' own processor
        per_view = SymmetricLocalAttnProcessor(views, {})(attn, x)
        torch.testing.assert_close(per_view, AttnProcessor2_0()(attn, x), atol=1e-5, rtol=1e-5)
        # a zero bias: diffusers' own processor on each group's views laid end to end
        unbiased = SymmetricLocalAttnProcessor(views, {length: torch.zeros(views * length, views * length)})(attn, x)
        reference = AttnProcessor2_0()(attn, x.reshape(groups, views * length, 16)).reshape(groups * views, length, 16)
        torch.testing.assert_close(unbiased, reference, atol=1e-5, rtol=1e-5)
        # with bias: softmax(q k^T / sqrt(d) + b) v written out
        bias = torch.randn(views * length, views * length)
        biased = SymmetricLocalAttnProcessor(views, {length: bias})(attn, x)
        joint = x.reshape(groups, views * length, 16)
        q, k, v = (f(joint).reshape(groups, -1, 2, 8).transpose(1, 2) for f in (attn.to_q, attn.to_k, attn.to_v))
        weights = torch.softmax(q @ k.transpose(-1, -2) / np.sqrt(8) + bias, dim=-1)
        expected = attn.to_out[0]((weights @ v).transpose(1, 2).reshape(groups, -1, 16)).reshape(groups * views, length, 16)
        torch.testing.assert_close(biased, expected, atol=1e-5, rtol=1e-5)
    assert (biased - unbiased).abs().max() > 1e-3


def test_symmetric_bias_changes_attention_output():
    attn = _attention_layer()
    rng = np.random.default_rng(2)
    right = rng.uniform([0.02, 0.0, -0.1], [0.2, 0.3, 0.1], size=(8, 3))
    p = np.concatenate([right, right * MIRROR])  # two views of 8 tokens: right half, left half
    on = np.ones(16, dtype=bool)
    x = torch.randn(2, 8, 16)
    with torch.no_grad():
        out = {w: SymmetricLocalAttnProcessor(2, {8: local_attention_bias(p, on, 3.0, 0.05, w)})(attn, x) for w in (0.0, 1.0)}
        off = SymmetricLocalAttnProcessor(2, {8: torch.zeros(16, 16)})(attn, x)
    assert (out[0.0] - off).abs().max() > 1e-3 and (out[1.0] - out[0.0]).abs().max() > 1e-3


def test_strong_symmetric_bias_makes_mirror_tokens_attend_alike():
    # Two views: 8 surface points on the right half and their mirror images. With the mirrored term at
    # full weight, a token and its mirror image get the same bias toward the same pair of keys (itself and
    # its mirror image); with small activations the content logits barely tell those keys apart, so the
    # two outputs agree. Without the mirrored term each token keeps to itself.
    attn = _attention_layer()
    rng = np.random.default_rng(3)
    right = rng.uniform([0.05, 0.0, -0.1], [0.2, 0.3, 0.1], size=(8, 3))
    right[:, 1] = np.arange(8) * 0.05  # well apart: only a point and its mirror image are within the radius
    p = np.concatenate([right, right * MIRROR])
    on = np.ones(16, dtype=bool)
    x = 0.05 * torch.randn(2, 8, 16)
    with torch.no_grad():
        out = {w: SymmetricLocalAttnProcessor(2, {8: local_attention_bias(p, on, 30.0, 0.01, w)})(attn, x) for w in (0.0, 1.0)}
    mirror_error = {w: (o[0] - o[1]).abs().mean().item() for w, o in out.items()}
    assert mirror_error[1.0] < 0.02 * mirror_error[0.0], mirror_error


def test_processor_rejects_cross_attention_and_partial_groups():
    attn = _attention_layer()
    processor = SymmetricLocalAttnProcessor(3, {})
    with pytest.raises(InvalidParameterError, match="whole number of 3-view groups"):
        processor(attn, torch.randn(4, 5, 16))
    with pytest.raises(InvalidParameterError, match="self-attention only"):
        processor(attn, torch.randn(3, 5, 16), encoder_hidden_states=torch.randn(3, 2, 16))


def test_attention_settings_ranges():
    with pytest.raises(InvalidParameterError, match="symmetry_weight"):
        LocalAttentionSettings(symmetry_weight=1.5)


def test_ddim_step_matches_diffusers_scheduler():
    from diffusers import DDIMScheduler

    from tailor_warp.texture.diffusion import ddim_step

    scheduler = DDIMScheduler(beta_start=0.00085, beta_end=0.012, beta_schedule="scaled_linear", steps_offset=1, clip_sample=False,
                              timestep_spacing="leading")
    scheduler.set_timesteps(10)
    x, eps = torch.randn(2, 4, 8, 8), torch.randn(2, 4, 8, 8)
    for t in (int(scheduler.timesteps[0]), int(scheduler.timesteps[-1])):
        a = scheduler.alphas_cumprod[t]
        previous = t - 100
        a_prev = scheduler.alphas_cumprod[previous] if previous >= 0 else scheduler.final_alpha_cumprod
        x0 = (x - (1 - a).sqrt() * eps) / a.sqrt()
        expected = scheduler.step(eps, t, x, eta=0.0).prev_sample
        torch.testing.assert_close(ddim_step(x0, eps, a_prev), expected, atol=1e-5, rtol=1e-5)


# --- the loop end to end on a tiny SDXL + ControlNet ----------------------------------------------


def _tube(segments: int = 24, rings: int = 6, radius: float = 0.15, height: float = 0.4):
    """An open cylinder about the Y axis (its own mirror image under x -> -x), unrolled in UV with a seam at the back."""
    angle = 2 * np.pi * np.arange(segments + 1) / segments
    y = np.linspace(0.0, height, rings)
    grid = np.stack([radius * np.sin(angle[:-1])[None].repeat(rings, 0), y[:, None].repeat(segments, 1),
                     radius * np.cos(angle[:-1])[None].repeat(rings, 0)], axis=-1)
    vertices = grid.reshape(-1, 3)
    uv = np.stack(np.meshgrid(0.05 + 0.9 * angle / (2 * np.pi), 0.3 + 0.4 * y / height), axis=-1).reshape(-1, 2)
    faces, uv_faces = [], []
    for r in range(rings - 1):
        for c in range(segments):
            a, b = r * segments + c, r * segments + (c + 1) % segments
            ua, ub = r * (segments + 1) + c, r * (segments + 1) + c + 1
            faces += [[a, b, b + segments], [a, b + segments, a + segments]]
            uv_faces += [[ua, ub, ub + segments + 1], [ua, ub + segments + 1, ua + segments + 1]]
    return vertices, np.array(faces), uv, np.array(uv_faces)


def _tiny_pipeline_directory(path):
    from tailor_warp.diffusers_import import import_diffusers

    diffusers = import_diffusers("this test")
    from transformers import CLIPTextConfig, CLIPTextModel, CLIPTextModelWithProjection

    from tailor_warp.bench.texture_diffusion import letter_tokenizer

    tokenizer = letter_tokenizer(path)
    vocab = tokenizer.get_vocab()
    torch.manual_seed(0)
    text = CLIPTextConfig(hidden_size=32, intermediate_size=37, num_attention_heads=4, num_hidden_layers=2,
                          vocab_size=len(vocab), projection_dim=32, hidden_act="gelu", bos_token_id=0, eos_token_id=2,
                          pad_token_id=1)
    # SDXL's architecture at toy width: text-time conditioning (6 time ids x 8 + the pooled 32 = 80),
    # cross-attention on both encoders' hidden states (32 + 32), self-attention at the second level.
    blocks = {"block_out_channels": (32, 64), "layers_per_block": 1, "down_block_types": ("DownBlock2D", "CrossAttnDownBlock2D"),
              "attention_head_dim": (2, 4), "use_linear_projection": True, "addition_embed_type": "text_time",
              "addition_time_embed_dim": 8, "transformer_layers_per_block": (1, 1), "projection_class_embeddings_input_dim": 80,
              "cross_attention_dim": 64, "in_channels": 4}
    unet = diffusers.UNet2DConditionModel(sample_size=16, out_channels=4, up_block_types=("CrossAttnUpBlock2D", "UpBlock2D"), **blocks)
    controlnet = diffusers.ControlNetModel(conditioning_embedding_out_channels=(16, 32), **blocks)
    vae = diffusers.AutoencoderKL(block_out_channels=(32, 64), in_channels=3, out_channels=3, latent_channels=4, sample_size=32,
                                  down_block_types=("DownEncoderBlock2D",) * 2, up_block_types=("UpDecoderBlock2D",) * 2)
    scheduler = diffusers.EulerDiscreteScheduler(beta_start=0.00085, beta_end=0.012, beta_schedule="scaled_linear",
                                                 steps_offset=1, timestep_spacing="leading")
    pipeline = diffusers.StableDiffusionXLControlNetPipeline(
        vae=vae, text_encoder=CLIPTextModel(text), text_encoder_2=CLIPTextModelWithProjection(text), tokenizer=tokenizer,
        tokenizer_2=tokenizer, unet=unet, controlnet=controlnet, scheduler=scheduler)
    pipeline.save_pretrained(path / "model")
    return pipeline, path / "model"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from tailor_warp.texture.diffusion import load_texture_pipeline

    built, folder = _tiny_pipeline_directory(tmp_path_factory.mktemp("sdxl"))
    return built, folder, load_texture_pipeline(folder)


def _settings(**changes):
    from tailor_warp.texture.diffusion import DiffusionSettings

    base = DiffusionSettings(steps=3, resolution=32, texture_size=64, latent_texture_size=48, guidance_scale=3.0)
    return dataclasses.replace(base, **changes)


def test_save_load_round_trip_keeps_every_weight(tiny):
    built, _, loaded = tiny
    for name in ("unet", "controlnet", "vae", "text_encoder", "text_encoder_2"):
        ours, theirs = getattr(built, name).state_dict(), getattr(loaded, name).state_dict()
        assert ours.keys() == theirs.keys()
        assert all(torch.equal(ours[k], theirs[k]) for k in ours), name
    assert loaded.scheduler.config.beta_schedule == "scaled_linear"


def test_load_rejects_a_folder_without_the_pipeline(tmp_path):
    from tailor_warp.texture.diffusion import load_texture_pipeline

    with pytest.raises(InputFileError, match="model_index.json"):
        load_texture_pipeline(tmp_path)
    (tmp_path / "model_index.json").write_text(json.dumps({"_class_name": "StableDiffusion3Pipeline"}))
    with pytest.raises(InputFileError, match="expected a StableDiffusionXLControlNetPipeline"):
        load_texture_pipeline(tmp_path)


def test_texture_lands_in_uv_space_where_the_views_see_the_garment(tiny):
    from tailor_warp.texture.bake import texel_map
    from tailor_warp.texture.diffusion import diffusion_texture

    pipeline = tiny[2]
    v, f, uv, uvf = _tube()
    result = diffusion_texture(pipeline, v, f, uv, uvf, "red striped shirt", settings=_settings(), seed=3)
    assert result.albedo.shape == (64, 64, 3) and result.weight.shape == (64, 64) and len(result.views) == 6
    charts = texel_map(result.renders[0].surface, 64).charts
    seen = result.weight > 0
    assert not seen[~charts].any()
    assert seen[charts].mean() > 0.98  # six equator views see all of an open tube's outside
    colours = result.albedo[seen]
    assert np.all((colours >= 0) & (colours <= 1)) and colours.std() > 1e-3
    # the same seed gives the same texture
    again = diffusion_texture(pipeline, v, f, uv, uvf, "red striped shirt", settings=_settings(), seed=3)
    np.testing.assert_array_equal(again.albedo, result.albedo)


def _final_latents(pipeline, settings, symmetric=True):
    from tailor_warp.texture.diffusion import _Denoiser, _view_geometry

    v, f, uv, uvf = _tube()
    views = _view_geometry(pipeline, v, f, uv, uvf, settings, ())
    denoiser = _Denoiser(pipeline, views, "a plaid shirt", settings, symmetric)
    latents = denoiser.denoise(denoiser.consistent_noise(torch.Generator().manual_seed(0)), denoiser.timesteps())
    return latents, views


def _disagreement(latents, views, size):
    """Mean difference on the garment between each view's latents and the views' consensus
    (baked together and seen again): 0 when every view shows the same UV latent texture."""
    from tailor_warp.texture.bake import bake, reproject

    images = [x.permute(1, 2, 0).numpy() for x in latents.float()]
    consensus = reproject(bake(images, views.latent_renders, size)[0], views.latent_renders)
    return float(np.mean([np.abs(c - i)[r.mask].mean() for c, i, r in zip(consensus, images, views.latent_renders)]))


def test_synchronized_views_agree_and_unsynchronized_ones_do_not(tiny):
    pipeline = tiny[2]
    synced, views = _final_latents(pipeline, _settings(sync_end=1.0))
    free, _ = _final_latents(pipeline, _settings(sync_end=0.0))
    together, apart = _disagreement(synced, views, 48), _disagreement(free, views, 48)
    assert together < 0.25 * apart, (together, apart)


def test_symmetric_attention_changes_the_result_and_processors_are_restored(tiny):
    pipeline = tiny[2]
    before = {name: type(p) for name, p in pipeline.unet.attn_processors.items()}
    symmetric, _ = _final_latents(pipeline, _settings(steps=2, sync_end=0.0), symmetric=True)
    plain, _ = _final_latents(pipeline, _settings(steps=2, sync_end=0.0), symmetric=False)
    assert (symmetric - plain).abs().max() > 1e-4
    assert {name: type(p) for name, p in pipeline.unet.attn_processors.items()} == before
    set_symmetric_local_attention(pipeline.unet, SymmetricLocalAttnProcessor(6, {}))
    kinds = {name: type(p).__name__ for name, p in pipeline.unet.attn_processors.items()}
    assert all((kind == "SymmetricLocalAttnProcessor") == name.endswith("attn1.processor") for name, kind in kinds.items())
    pipeline.unet.set_attn_processor({name: before[name]() for name in before})


def test_sdedit_refinement_rebakes_seen_texels_and_keeps_the_rest(tiny):
    from tailor_warp.texture.diffusion import sdedit_refine

    pipeline = tiny[2]
    v, f, uv, uvf = _tube()
    albedo = np.full((40, 40, 3), 0.5, dtype=np.float32)  # another size than the settings' texture
    albedo[:, :, 0] = np.linspace(0.0, 1.0, 40)[None]
    edit = np.ones((40, 40), dtype=np.float32)
    edit[:, :20] = 0.0  # the left half of the texture is kept
    result = sdedit_refine(pipeline, albedo, v, f, uv, uvf, "a denim skirt", settings=_settings(refine_strength=0.5),
                           edit_mask=edit)
    seen = result.weight > 0
    assert result.albedo.shape == albedo.shape and seen.any() and (~seen).any()
    np.testing.assert_array_equal(result.albedo[~seen], albedo[~seen])
    np.testing.assert_array_equal(result.albedo[:, :20], albedo[:, :20])
    changed = seen.copy()
    changed[:, :20] = False
    assert np.abs(result.albedo[changed] - albedo[changed]).mean() > 1e-3
    with pytest.raises(InvalidParameterError, match=r"expected \(S, S, 3\)"):
        sdedit_refine(pipeline, albedo[..., 0], v, f, uv, uvf, "a skirt", settings=_settings())
    with pytest.raises(InvalidParameterError, match="edit mask"):
        sdedit_refine(pipeline, albedo, v, f, uv, uvf, "a skirt", settings=_settings(), edit_mask=edit[:10])


def _chart_texels(uv: np.ndarray, uv_faces: np.ndarray, size: int) -> np.ndarray:
    """(size, size) bool: texel centres inside some UV triangle, each triangle tested against every
    texel centre of its bounding box (barycentric weights >= -1e-9)."""
    inside = np.zeros((size, size), dtype=bool)
    for a, b, c in np.asarray(uv, dtype=np.float64)[uv_faces]:
        lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
        cols = np.arange(max(int(lo[0] * size) - 1, 0), min(int(hi[0] * size) + 2, size))
        rows = np.arange(max(int((1.0 - hi[1]) * size) - 1, 0), min(int((1.0 - lo[1]) * size) + 2, size))
        col, row = np.meshgrid(cols, rows)
        p = np.stack([(col + 0.5) / size, 1.0 - (row + 0.5) / size], axis=-1)
        area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
        wb = ((p[..., 0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (p[..., 1] - a[1])) / area
        wc = ((b[0] - a[0]) * (p[..., 1] - a[1]) - (p[..., 0] - a[0]) * (b[1] - a[1])) / area
        inside[row, col] |= (wb >= -1e-9) & (wc >= -1e-9) & (wb + wc <= 1.0 + 1e-9)
    return inside


def test_the_stage_paints_with_the_tiny_models_folder_then_refines_by_sdedit(tiny, monkeypatch):
    """backend=diffusers through the texture stage, the tiny models' folder as its model: the first
    pass lands on the charts (found here by barycentric tests at texel centres) and sees at least
    99.5 % of their texels, the stage fills the rest, and its albedo is the SDEdit pass's output,
    which started from the filled first pass and redid the texels the views saw obliquely."""
    from test_texture_refine import tube_garment

    from tailor_warp.spec import GarmentSpec
    from tailor_warp.texture import diffusion
    from tailor_warp.texture.stage import texture_garments

    calls = {}

    def spying(name):
        original = getattr(diffusion, name)

        def spy(*args, **kwargs):
            calls[name] = (args, kwargs, original(*args, **kwargs))
            return calls[name][2]

        return spy

    for name in ("diffusion_texture", "sdedit_refine"):
        monkeypatch.setattr(diffusion, name, spying(name))
    garment, size = tube_garment(), 64
    spec = GarmentSpec("upper", "tshirt", texture_description="red striped shirt")
    (result,) = texture_garments([spec], [garment], backend="diffusers", model_dir=str(tiny[1]), device="cpu", size=size,
                                 diffusion=_settings(resolution=64, refine_strength=0.5))
    first = calls["diffusion_texture"][2]
    charts = _chart_texels(garment.uv, garment.uv_faces, size)
    seen = first.weight > 0
    assert not seen[~charts].any()
    assert seen[charts].mean() >= 0.995
    assert result.figures["coverage"] >= 0.995 and result.figures["views"] == 6
    args, kwargs, refined = calls["sdedit_refine"]
    start = args[1]  # the albedo SDEdit started from: the first pass where seen (seam texels averaged), filled elsewhere
    assert np.isfinite(start).all() and (np.abs(start[seen] - first.albedo[seen]).max(axis=1) < 1e-6).mean() > 0.9
    np.testing.assert_allclose(kwargs["edit_mask"], 1.0 - first.weight / first.weight.max(), atol=1e-6)
    np.testing.assert_array_equal(result.albedo, np.round(np.clip(refined.albedo, 0.0, 1.0) * 255.0).astype(np.uint8))
    assert np.abs(refined.albedo - start)[seen].mean() > 1e-3


def test_depth_control_image_and_view_prompts_follow_the_renders():
    from tailor_warp.texture.diffusion import depth_control_image, view_prompt
    from tailor_warp.texture.render import equator_cameras, render_views

    v, f, uv, uvf = _tube()
    renders = render_views(v, f, uv, uvf, equator_cameras(v.min(axis=0), v.max(axis=0), count=6, resolution=32))
    image = depth_control_image(renders[0])
    mask, depth = renders[0].mask, renders[0].depth
    assert image.shape == (32, 32, 3) and np.all(image[~mask] == 0)
    assert image[mask, 0].max() == pytest.approx(1.0) and image[mask, 0].min() == pytest.approx(0.2)
    order = np.argsort(depth[mask])
    assert np.all(np.diff(image[mask, 0][order]) <= 1e-6)  # nearer is brighter
    sides = [view_prompt("a shirt", r).split(", ")[-1] for r in renders]
    assert sides == ["front view", "side view", "side view", "back view", "side view", "side view"]


def test_attention_biases_cover_the_attention_resolutions_within_the_token_limit(tiny, monkeypatch):
    from tailor_warp.texture import diffusion
    from tailor_warp.texture.render import equator_cameras, render_views

    unet = tiny[2].unet  # self-attention at the second level only: 8 x 8 tokens of a 16 x 16 latent
    v, f, uv, uvf = _tube()
    renders = render_views(v, f, uv, uvf, equator_cameras(v.min(axis=0), v.max(axis=0), count=6, resolution=16))
    biases = diffusion._attention_biases(unet, renders, LocalAttentionSettings(), torch.float32)
    assert list(biases) == [64] and biases[64].shape == (6 * 64, 6 * 64) and biases[64].max() > 0
    monkeypatch.setattr(diffusion, "MAX_JOINT_TOKENS", 6 * 64 - 1)
    assert diffusion._attention_biases(unet, renders, LocalAttentionSettings(), torch.float32) == {}


@pytest.mark.slow
def test_full_size_sdxl_configs_have_the_published_sizes_and_step_at_1024_px(tmp_path):
    """The benchmark's SDXL architectures, on the meta device (shapes only, no memory): parameter
    counts of SDXL base 1.0's UNet, VAE and text encoders, and one ControlNet + UNet step of six
    1024 px views with the joint biased attention at both of SDXL's attention resolutions."""
    from tailor_warp.bench.texture_diffusion import random_pipeline

    pipeline = random_pipeline("sdxl", "meta", torch.float16, tmp_path)
    counts = {name: sum(p.numel() for p in getattr(pipeline, name).parameters())
              for name in ("unet", "vae", "text_encoder", "text_encoder_2")}
    assert counts == {"unet": 2_567_463_684, "vae": 83_653_863, "text_encoder": 123_060_480, "text_encoder_2": 694_659_840}
    views = 6
    biases = {n: torch.zeros(views * n, views * n, device="meta", dtype=torch.float16) for n in (64 * 64, 32 * 32)}
    set_symmetric_local_attention(pipeline.unet, SymmetricLocalAttnProcessor(views, biases))
    with torch.no_grad():
        embeds, negative, pooled, negative_pooled = pipeline.encode_prompt(
            ["a shirt"] * views, device="meta", do_classifier_free_guidance=True, negative_prompt=["blurry"] * views)
        x = torch.zeros(2 * views, 4, 128, 128, device="meta", dtype=torch.float16)
        added = {"text_embeds": torch.cat([negative_pooled, pooled]), "time_ids": torch.zeros(2 * views, 6, device="meta")}
        context = torch.cat([negative, embeds])
        control = torch.zeros(2 * views, 3, 1024, 1024, device="meta", dtype=torch.float16)
        down, mid = pipeline.controlnet(x, torch.tensor(500), encoder_hidden_states=context, controlnet_cond=control,
                                        added_cond_kwargs=added, return_dict=False)
        out = pipeline.unet(x, torch.tensor(500), encoder_hidden_states=context, down_block_additional_residuals=down,
                            mid_block_additional_residual=mid, added_cond_kwargs=added, return_dict=False)[0]
    assert out.shape == x.shape
