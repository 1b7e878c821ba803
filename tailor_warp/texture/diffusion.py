"""The ``diffusers`` texture backend: SDXL + depth ControlNet, synchronized multi-view denoising.

Tailor section 3.4, in the spirit of SyncMVD. The garment is rendered from the paper's six
equator views (:mod:`tailor_warp.texture.render`); their depth maps condition a depth ControlNet
on SDXL, and the latents of all views are denoised together:

1. A latent texture W_T ~ N(0, 1) in the garment's UV space is re-projected into every view, so the
   initial noise of the views agrees wherever they see the same surface point.
2. At each DDIM step every view predicts its clean latent z_0|t. Those are baked into one UV latent
   texture W_0|t (the cos^k view weights with the paper's front/back reweighting,
   :func:`tailor_warp.texture.bake.bake`), which is re-projected into every view and replaces the
   views' own predictions on the garment; the DDIM update then continues from the merged z_0|t.
   Merging stops after ``sync_end`` of the steps (SyncMVD's 0.8): the last steps refine each view's
   detail on its own, and the final RGB bake merges them again.
3. Self-attention is joint over all views with the symmetric local attention bias
   (:mod:`tailor_warp.texture.diffusion_attention`), mirrored term on when the spec asks for a
   symmetric texture.
4. The decoded views are baked into the albedo texture.

:func:`sdedit_refine` is the paper's UV refinement by SDEdit: the (filled) texture is re-projected
into the views, noised to a moderate timestep, denoised by the same synchronized loop and baked again.

The model is a local diffusers folder of ``StableDiffusionXLControlNetPipeline`` (``save_pretrained``
output: unet, controlnet, vae, text_encoder, text_encoder_2, tokenizers, scheduler); nothing is
downloaded. The pipeline's own scheduler config is reused as DDIM (deterministic, eta 0).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from tailor_warp.diffusers_import import import_diffusers, model_index
from tailor_warp.errors import InputFileError, InvalidParameterError, check_range
from tailor_warp.progress import progress_bar
from tailor_warp.texture.bake import bake, reproject
from tailor_warp.texture.diffusion_attention import (
    MAX_JOINT_TOKENS,
    LocalAttentionSettings,
    SymmetricLocalAttnProcessor,
    local_attention_bias,
    set_symmetric_local_attention,
    token_grid,
)
from tailor_warp.texture.render import ViewRender, equator_cameras, render_views

logger = logging.getLogger(__name__)

PIPELINE_CLASS = "StableDiffusionXLControlNetPipeline"
LATENT_BAKE_K = 3.0  # cos^k of the latent merges; one exponent, so one bake plan serves every step


@dataclass(frozen=True)
class DiffusionSettings:
    """The diffusion backend's settings. Defaults: the paper's six equator views with SDXL at its
    native 1024 px, SyncMVD's 30 steps, merge end 0.8 and control scale, a 1K texture (the paper
    upsamples 1K to 2K in its refinement)."""

    steps: int = 30
    guidance_scale: float = 7.5
    controlnet_scale: float = 0.8
    resolution: int = 1024  # view images, pixels (square)
    views: int = 6
    latent_texture_size: int = 512  # UV latent texture: finer than the views' latents, so noise stays i.i.d. per pixel
    texture_size: int = 1024
    sync_end: float = 0.8  # fraction of the steps whose clean latents are merged through the UV texture
    # None: diffusers' own attention, each view attending to itself only (no cross-view attention)
    attention: LocalAttentionSettings | None = field(default_factory=LocalAttentionSettings)
    negative_prompt: str = "blurry, low quality, text, watermark, shadows, harsh lighting"
    view_prompts: bool = True  # append "front view" / "side view" / "back view" per view, as SyncMVD does
    refine_strength: float = 0.35  # SDEdit: how far the refinement pass noises the texture (0 .. 1; 0: the stage skips it)

    def __post_init__(self) -> None:
        if self.steps < 1 or self.views < 1 or self.resolution < 8 or self.texture_size < 1 or self.latent_texture_size < 1:
            raise InvalidParameterError(f"diffusion settings steps={self.steps}, views={self.views}, resolution={self.resolution}, "
                                        f"texture sizes {self.texture_size}/{self.latent_texture_size}: expected positive "
                                        "integers and a resolution of at least 8 px")
        check_range("diffusion", "sync_end", self.sync_end, 0.0, 1.0)
        check_range("diffusion", "refine_strength", self.refine_strength, 0.0, 1.0)
        check_range("diffusion", "guidance_scale", self.guidance_scale, 0.0, 100.0)
        check_range("diffusion", "controlnet_scale", self.controlnet_scale, 0.0, 10.0)


@dataclass
class DiffusionTexture:
    """A texture from the diffusion backend, in the garment's UV space (texel row 0 at the top, USD ``st``)."""

    albedo: np.ndarray  # (S, S, 3) float32 sRGB in [0, 1]; 0 where no view sees the texel
    weight: np.ndarray  # (S, S) float32 total bake weight; 0: seen by no view (left to the refinement's fill)
    views: list[np.ndarray]  # (H, W, 3) float32 the generated view images
    renders: list[ViewRender]


def load_texture_pipeline(model_dir: str | Path, device: str = "cpu", dtype: torch.dtype | None = None):
    """A ``StableDiffusionXLControlNetPipeline`` from a local folder (``model_index.json`` and its
    components, as ``save_pretrained`` writes them); never downloads."""
    model_dir = Path(model_dir)
    index = model_index(model_dir, "texture model",
                        f"{PIPELINE_CLASS} folder (SDXL with a depth ControlNet, as written by save_pretrained)")
    if index.get("_class_name") != PIPELINE_CLASS:
        raise InputFileError(f"texture model {str(model_dir)!r} is a {index.get('_class_name')!r}: expected a {PIPELINE_CLASS} "
                             "folder (SDXL with a depth ControlNet in its controlnet/ subfolder)")
    diffusers = import_diffusers("the diffusers texture backend")
    if dtype is None:
        dtype = torch.float16 if str(device).startswith("cuda") else torch.float32
    try:
        pipeline = diffusers.StableDiffusionXLControlNetPipeline.from_pretrained(model_dir, dtype=dtype, local_files_only=True)
    except (OSError, ValueError) as exc:
        raise InputFileError(f"texture model {str(model_dir)!r} could not be loaded as {PIPELINE_CLASS}: {exc}") from None
    return pipeline.to(device)


def diffusion_texture(pipeline, vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, uv_faces: np.ndarray, prompt: str,
                      settings: DiffusionSettings | None = None, symmetric: bool = True, seed: int = 0,
                      occluders: tuple | list = (), progress: bool = False) -> DiffusionTexture:
    """Texture a garment (face-varying ``uv``) from ``prompt``: synchronized multi-view diffusion, then bake.

    ``occluders`` ([(vertices, faces), ...], the body and other garments) hide what they cover.
    ``symmetric`` turns on the mirrored term of the local attention (the spec's ``symmetric_texture``).
    """
    s = settings or DiffusionSettings()
    views = _view_geometry(pipeline, vertices, faces, uv, uv_faces, s, occluders)
    denoiser = _Denoiser(pipeline, views, prompt, s, symmetric)
    timesteps = denoiser.timesteps()
    latents = denoiser.consistent_noise(torch.Generator().manual_seed(int(seed)))
    latents = denoiser.denoise(latents, timesteps, progress)
    return _baked(denoiser.decode(latents), views, s.texture_size)


def sdedit_refine(pipeline, albedo: np.ndarray, vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, uv_faces: np.ndarray,
                  prompt: str, settings: DiffusionSettings | None = None, symmetric: bool = True, seed: int = 0,
                  occluders: tuple | list = (), edit_mask: np.ndarray | None = None, progress: bool = False) -> DiffusionTexture:
    """The paper's UV refinement by SDEdit: ``albedo`` (S, S, 3, sRGB in [0, 1], holes already filled)
    re-projected into the views, noised to ``settings.refine_strength`` of the schedule, denoised by
    the synchronized loop and baked again at the same size.

    ``edit_mask`` (S, S) in [0, 1] says how much of the refined colour each texel takes (the paper
    guides SDEdit by texture masks: for example one minus the first pass's normalized view weight,
    to redo what the views saw poorly); by default all of it. Texels no view sees keep their input.
    """
    s = settings or DiffusionSettings()
    albedo = np.asarray(albedo, dtype=np.float32)
    if albedo.ndim != 3 or albedo.shape[2] != 3 or albedo.shape[0] != albedo.shape[1]:
        raise InvalidParameterError(f"SDEdit refinement: albedo of shape {albedo.shape}: expected (S, S, 3)")
    edit = np.ones(albedo.shape[:2], dtype=np.float32) if edit_mask is None else np.asarray(edit_mask, dtype=np.float32)
    if edit.shape != albedo.shape[:2] or not np.all((edit >= 0) & (edit <= 1)):
        raise InvalidParameterError(f"SDEdit refinement: edit mask of shape {edit.shape}: expected {albedo.shape[:2]} "
                                    "with values in [0, 1]")
    views = _view_geometry(pipeline, vertices, faces, uv, uv_faces, s, occluders)
    denoiser = _Denoiser(pipeline, views, prompt, s, symmetric)
    timesteps = denoiser.timesteps()
    start = min(round(len(timesteps) * (1.0 - s.refine_strength)), len(timesteps) - 1)  # at least one step
    clean = denoiser.encode(reproject(albedo, views.renders))
    a = denoiser.alphas[int(timesteps[start])]
    noisy = a.sqrt() * clean + (1 - a).sqrt() * denoiser.consistent_noise(torch.Generator().manual_seed(int(seed)))
    result = _baked(denoiser.decode(denoiser.denoise(noisy, timesteps[start:], progress)), views, len(albedo))
    take = np.where(result.weight > 0, edit, 0.0)[..., None]
    result.albedo = (albedo + take * (result.albedo - albedo)).astype(np.float32)
    return result


@dataclass
class _Views:
    """The views' geometry at image and at latent resolution, and the ControlNet's depth images."""

    renders: list[ViewRender]  # image resolution
    latent_renders: list[ViewRender]  # latent resolution (image / the VAE's scale factor)
    control: torch.Tensor  # (V, 3, H, W) in [0, 1]: near bright, far dim, background black
    latent_mask: torch.Tensor  # (V, 1, h, w) bool


def _view_geometry(pipeline, vertices, faces, uv, uv_faces, s: DiffusionSettings, occluders) -> _Views:
    factor = int(pipeline.vae_scale_factor)
    levels = len(pipeline.unet.config.block_out_channels)
    multiple = factor * 2 ** (levels - 1)
    if s.resolution % multiple:
        raise InvalidParameterError(f"diffusion view resolution {s.resolution} px: expected a multiple of {multiple} "
                                    f"(the VAE's factor {factor} times the UNet's {2 ** (levels - 1)})")
    vertices = np.asarray(vertices, dtype=np.float64)
    cameras = equator_cameras(vertices.min(axis=0), vertices.max(axis=0), count=s.views, resolution=s.resolution)
    latent = s.resolution // factor
    small = [dataclasses.replace(c, width=latent, height=latent) for c in cameras]
    device = str(pipeline.unet.device)
    renders = render_views(vertices, faces, uv, uv_faces, cameras, occluders, device)
    latent_renders = render_views(vertices, faces, uv, uv_faces, small, occluders, device)
    control = torch.as_tensor(np.stack([depth_control_image(r) for r in renders])).permute(0, 3, 1, 2)
    mask = torch.as_tensor(np.stack([r.mask for r in latent_renders]))[:, None]
    return _Views(renders, latent_renders, control, mask)


def depth_control_image(render: ViewRender) -> np.ndarray:
    """(H, W, 3) float32 depth map in the convention depth ControlNets are trained on (MiDaS-like
    inverse depth): the nearest garment point 1, the farthest 0.2, background 0."""
    image = np.zeros(render.mask.shape, dtype=np.float32)
    if render.mask.any():
        d = render.depth[render.mask]
        near, far = float(d.min()), float(d.max())
        image[render.mask] = 1.0 - 0.8 * (d - near) / max(far - near, 1e-9)
    return np.repeat(image[..., None], 3, axis=2)


def view_prompt(prompt: str, render: ViewRender) -> str:
    """``prompt`` with the view's side named (the body faces +Z: a camera looking along -Z sees the front)."""
    look = float(render.camera.direction[2])
    side = "front view" if look < -0.7 else "back view" if look > 0.7 else "side view"
    return f"{prompt}, {side}"


class _Denoiser:
    """The synchronized DDIM loop over all views of one garment (text, control and attention set up once)."""

    def __init__(self, pipeline, views: _Views, prompt: str, s: DiffusionSettings, symmetric: bool) -> None:
        self.pipeline, self.views, self.settings = pipeline, views, s
        self.unet, self.controlnet, self.vae = pipeline.unet, pipeline.controlnet, pipeline.vae
        self.device, self.dtype = self.unet.device, self.unet.dtype
        diffusers = import_diffusers("the diffusers texture backend")
        self.scheduler = diffusers.DDIMScheduler.from_config(pipeline.scheduler.config)
        self.alphas = self.scheduler.alphas_cumprod.to(torch.float32)
        self.prediction = self.scheduler.config.prediction_type
        if self.prediction not in ("epsilon", "v_prediction"):
            raise InvalidParameterError(f"texture model's scheduler predicts {self.prediction!r}: expected 'epsilon' or 'v_prediction'")
        count = len(views.renders)
        texts = [view_prompt(prompt, r) if s.view_prompts else prompt for r in views.renders]
        with torch.no_grad():
            embeds, negative, pooled, negative_pooled = pipeline.encode_prompt(
                texts, device=self.device, num_images_per_prompt=1, do_classifier_free_guidance=True,
                negative_prompt=[s.negative_prompt] * count)
        self.embeds = torch.cat([negative, embeds]).to(self.dtype)
        self.pooled = torch.cat([negative_pooled, pooled]).to(self.dtype)
        size = float(s.resolution)
        self.time_ids = torch.tensor([[size, size, 0.0, 0.0, size, size]], device=self.device, dtype=self.dtype).repeat(2 * count, 1)
        self.control = torch.cat([views.control, views.control]).to(self.device, self.dtype)
        self.processor = None
        if s.attention is not None:
            attention = dataclasses.replace(s.attention, symmetry_weight=s.attention.symmetry_weight if symmetric else 0.0)
            biases = _attention_biases(self.unet, views.latent_renders, attention, self.dtype)
            self.processor = SymmetricLocalAttnProcessor(count, biases)

    def timesteps(self) -> torch.Tensor:
        self.scheduler.set_timesteps(self.settings.steps)
        return self.scheduler.timesteps

    def consistent_noise(self, generator: torch.Generator) -> torch.Tensor:
        """(V, 4, h, w) unit Gaussian noise that agrees between views on the garment: a UV noise texture
        re-projected (rescaled to unit variance: bilinear lookups average neighbouring texels), fresh
        noise on the background."""
        size = self.settings.latent_texture_size
        channels = int(self.unet.config.in_channels)
        texture = torch.randn((size, size, channels), generator=generator).numpy()
        seen = reproject(texture, self.views.latent_renders)
        mask = self.views.latent_mask
        on = torch.as_tensor(np.stack(seen)).permute(0, 3, 1, 2)
        on = on / on[mask.expand_as(on)].std().clamp_min(1e-6)
        background = torch.randn(on.shape, generator=generator)
        return torch.where(mask, on, background).to(self.device, self.dtype)

    def denoise(self, latents: torch.Tensor, timesteps: torch.Tensor, progress: bool = False) -> torch.Tensor:
        """``latents`` (V, 4, h, w) at ``timesteps[0]`` denoised to the clean latents, merged through
        the UV latent texture for the first ``sync_end`` of the whole schedule."""
        s = self.settings
        schedule = [int(t) for t in self.scheduler.timesteps]
        merges = round(s.sync_end * len(schedule))
        step_size = self.scheduler.config.num_train_timesteps // len(schedule)
        saved = self.unet.attn_processors
        if self.processor is not None:
            set_symmetric_local_attention(self.unet, self.processor)
        try:
            with progress_bar("texture diffusion", len(timesteps), progress) as advance, torch.no_grad():
                for t in timesteps:
                    t = int(t)
                    x0, eps = self._predict(latents, t)
                    if schedule.index(t) < merges:
                        x0 = self._merged(x0)
                        eps = (latents.float() - self.alphas[t].sqrt() * x0) / (1 - self.alphas[t]).sqrt()
                    previous = t - step_size
                    a_prev = self.alphas[previous] if previous >= 0 else self.scheduler.final_alpha_cumprod.float()
                    latents = ddim_step(x0, eps, a_prev).to(self.dtype)
                    advance()
        finally:
            self.unet.set_attn_processor(saved)
        return latents

    def _predict(self, latents: torch.Tensor, t: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The guided clean latent and noise of every view at timestep ``t`` (float32)."""
        s = self.settings
        both = torch.cat([latents, latents]).to(self.dtype)
        timestep = torch.tensor(t, device=self.device)
        added = {"text_embeds": self.pooled, "time_ids": self.time_ids}
        down, mid = self.controlnet(both, timestep, encoder_hidden_states=self.embeds, controlnet_cond=self.control,
                                    conditioning_scale=s.controlnet_scale, guess_mode=False, added_cond_kwargs=added,
                                    return_dict=False)
        out = self.unet(both, timestep, encoder_hidden_states=self.embeds, down_block_additional_residuals=down,
                        mid_block_additional_residual=mid, added_cond_kwargs=added, return_dict=False)[0].float()
        uncond, cond = out.chunk(2)
        out = uncond + s.guidance_scale * (cond - uncond)
        x, a = latents.float(), self.alphas[t]
        if self.prediction == "epsilon":
            return (x - (1 - a).sqrt() * out) / a.sqrt(), out
        return a.sqrt() * x - (1 - a).sqrt() * out, (1 - a).sqrt() * x + a.sqrt() * out

    def _merged(self, x0: torch.Tensor) -> torch.Tensor:
        """The clean latents of all views baked into one UV latent texture and re-projected: on the
        garment every view takes the shared texture's value, off it keeps its own."""
        renders = self.views.latent_renders
        images = [view.permute(1, 2, 0).cpu().numpy() for view in x0]
        texture, weight = bake(images, renders, self.settings.latent_texture_size, k=LATENT_BAKE_K)
        # Look up (texture * seen, seen) and divide: bilinear lookups at chart borders must not
        # average in texels no view saw.
        seen = (weight > 0).astype(np.float32)[..., None]
        looked = torch.as_tensor(np.stack(reproject(np.concatenate([texture * seen, seen], axis=2), renders)))
        looked = looked.permute(0, 3, 1, 2).to(x0.device)
        value, count = looked[:, :-1], looked[:, -1:]
        on = self.views.latent_mask.to(x0.device) & (count > 1e-6)
        return torch.where(on, value / count.clamp_min(1e-6), x0)

    def decode(self, latents: torch.Tensor) -> list[np.ndarray]:
        """(H, W, 3) float32 images in [0, 1], one view at a time (float32 where the VAE overflows in half)."""
        vae = self.vae
        dtype = _vae_work_dtype(vae)
        images = []
        with torch.no_grad(), _vae_dtype(vae, dtype):
            for view in latents:
                z = view[None].to(dtype) / vae.config.scaling_factor
                image = vae.decode(z, return_dict=False)[0][0].float()
                images.append(((image.clamp(-1, 1) + 1) / 2).permute(1, 2, 0).cpu().numpy())
        return images

    def encode(self, images: list[np.ndarray]) -> torch.Tensor:
        """(V, 4, h, w) float32 latents (the posterior mean) of (H, W, 3) images in [0, 1]."""
        vae = self.vae
        dtype = _vae_work_dtype(vae)
        out = []
        with torch.no_grad(), _vae_dtype(vae, dtype):
            for image in images:
                x = torch.as_tensor(image).permute(2, 0, 1)[None].to(self.device, dtype) * 2 - 1
                out.append(vae.encode(x).latent_dist.mean.float() * vae.config.scaling_factor)
        return torch.cat(out).to(self.device)


def ddim_step(x0: torch.Tensor, eps: torch.Tensor, alpha_prev: torch.Tensor) -> torch.Tensor:
    """Deterministic DDIM (eta 0): x_prev = sqrt(a_prev) x0 + sqrt(1 - a_prev) eps."""
    return alpha_prev.sqrt() * x0 + (1 - alpha_prev).sqrt() * eps


def _attention_biases(unet, latent_renders: list[ViewRender], attention: LocalAttentionSettings,
                      dtype: torch.dtype) -> dict[int, torch.Tensor]:
    """The local attention bias of each UNet resolution that has self-attention, keyed by tokens per view.

    Down block k works at 1 / 2^k of the latent size (the last block does not downsample); the
    mid block shares the last block's size. Resolutions with more than ``MAX_JOINT_TOKENS`` tokens
    over all views get no bias and attend per view.
    """
    config = unet.config
    levels = len(config.down_block_types)
    with_attention = {k for k, kind in enumerate(config.down_block_types) if "Attn" in kind}
    if "Attn" in (config.mid_block_type or ""):
        with_attention.add(levels - 1)
    height, width = latent_renders[0].mask.shape
    biases = {}
    for k in sorted(with_attention):
        h, w = height // 2**k, width // 2**k
        if h * w * len(latent_renders) > MAX_JOINT_TOKENS:
            logger.warning("texture diffusion: %d views of %dx%d tokens are over %d; that resolution attends per view",
                           len(latent_renders), h, w, MAX_JOINT_TOKENS)
            continue
        points, seen = zip(*(token_grid(r.position, r.mask, h, w) for r in latent_renders))
        biases[h * w] = local_attention_bias(np.concatenate(points), np.concatenate(seen), attention.strength,
                                             attention.radius, attention.symmetry_weight, unet.device, dtype)
    return biases


def _baked(images: list[np.ndarray], views: _Views, size: int) -> DiffusionTexture:
    albedo, weight = bake(images, views.renders, size)
    return DiffusionTexture(np.clip(albedo, 0.0, 1.0).astype(np.float32), weight, images, views.renders)


def _vae_work_dtype(vae) -> torch.dtype:
    """The dtype the VAE decodes and encodes in: float32 for a half VAE whose config says it
    overflows in half (``force_upcast``, as SDXL's does), else the VAE's own."""
    upcast = vae.dtype == torch.float16 and vae.config.force_upcast
    return torch.float32 if upcast else vae.dtype


@contextlib.contextmanager
def _vae_dtype(vae, dtype: torch.dtype):
    """The VAE in ``dtype`` for the block, back in its own dtype after."""
    own = vae.dtype
    if own == dtype:
        yield
        return
    vae.to(dtype=dtype)
    try:
        yield
    finally:
        vae.to(dtype=own)


