"""Interval Score Matching (LucidDreamer) adapted to rectified flow, and SD3 guidance built on it.

Tailor's Eq. 1: grad_J L_ISM = w(t) [v(x_t, t, y) - v(x_s, s, 0)] dg/dJ. On a rectified-flow model
(x_sigma = (1 - sigma) x0 + sigma eps, the network predicts the velocity v = dx/dsigma ~ eps - x0)
LucidDreamer's deterministic DDIM inversion becomes Euler steps *forward* in sigma with the
unconditional velocity:

    x_s = x0 + sum_k (sigma_{k+1} - sigma_k) v(x_k, sigma_k, 0)      (sigma_0 = 0 up to sigma_s)
    x_t = x_s + (sigma_t - sigma_s) v(x_s, sigma_s, 0)

and the gradient on the latent x0 is w(t) [v_cfg(x_t, sigma_t, y) - v(x_s, sigma_s, 0)] (derivation
in reference/peers-njf-and-guidance.md section 3). The paper uses w(t) = 1 and draws t from
[500, 980] (of 1000) for the first half of the iterations, then from [50, 980].

Timesteps map to sigmas as FlowMatchEulerDiscreteScheduler does (``shift`` from the model's
scheduler config, 3.0 for SD3), and the transformer is called with ``timestep = 1000 sigma`` as the
SD3 pipeline does.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from tailor_warp.diffusers_import import import_diffusers, model_index
from tailor_warp.errors import InputFileError, InvalidParameterError
from tailor_warp.fit.render import random_cameras, render_normals

# v(x, sigma) -> velocity, the same shape as x
Velocity = Callable[[torch.Tensor, float], torch.Tensor]


def ism_gradient(x0: torch.Tensor, sigma_s: float, sigma_t: float, unconditional: Velocity, guided: Velocity,
                 inversion_steps: int = 1, weight: float = 1.0) -> torch.Tensor:
    """The ISM gradient on the clean latent ``x0``: ``weight * (v_cfg(x_t, t) - v(x_s, s, 0))``.

    ``unconditional`` is v(x, sigma, 0), ``guided`` the classifier-free-guided v(x, sigma, y);
    ``inversion_steps`` Euler steps carry x0 (sigma 0) to x_s. No graph is kept: the gradient is a
    target, applied to x0 by :func:`ism_surrogate_loss`.
    """
    if not 0.0 <= sigma_s <= sigma_t <= 1.0:
        raise InvalidParameterError(f"ISM sigmas s={sigma_s}, t={sigma_t}: expected 0 <= s <= t <= 1")
    with torch.no_grad():
        x = x0
        sigmas = np.linspace(0.0, sigma_s, max(int(inversion_steps), 1) + 1) if sigma_s > 0 else [0.0]
        for a, b in itertools.pairwise(sigmas):
            x = x + (b - a) * unconditional(x, float(a))
        target = unconditional(x, float(sigma_s))
        x_t = x + (sigma_t - sigma_s) * target
        return weight * (guided(x_t, float(sigma_t)) - target)


def ism_surrogate_loss(x0: torch.Tensor, gradient: torch.Tensor) -> torch.Tensor:
    """A scalar whose gradient with respect to ``x0`` is exactly ``gradient`` (summed over views)."""
    return (torch.nan_to_num(gradient).detach() * x0).sum()


def sigma_of_timestep(t: float, shift: float = 3.0, train_timesteps: int = 1000) -> float:
    """The flow-matching sigma of timestep ``t`` (FlowMatchEulerDiscreteScheduler's static shift)."""
    u = t / train_timesteps
    return shift * u / (1.0 + (shift - 1.0) * u)


@dataclass(frozen=True)
class ISMSettings:
    """ISM guidance settings; defaults follow Tailor (batch 4, w = 1, the two timestep ranges) and
    LucidDreamer (interval 80, inversion stride 200 with at most 5 steps, guidance scale 7.5)."""

    guidance_scale: float = 7.5
    resolution: int = 512  # SD3's VAE downsamples 8x: 64 x 64 latents
    views: int = 4
    interval: int = 80
    inversion_stride: int = 200
    max_inversion_steps: int = 5
    warmup_fraction: float = 0.5  # Tailor: the first 300 of 600 iterations
    warmup_timesteps: tuple[int, int] = (500, 980)
    timesteps: tuple[int, int] = (50, 980)
    elevation_deg: tuple[float, float] = (-10.0, 30.0)
    half_extent: float = 1.1  # the garment is normalized to [-1, 1]: a small margin around it
    weight: float = 1.0


def inversion_steps(t: float, settings: ISMSettings) -> int:
    """Euler steps of the inversion from 0 to ``t - interval``: one per ``inversion_stride``
    timesteps, at least 1 and at most ``max_inversion_steps`` (LucidDreamer's rule)."""
    t_s = max(t - settings.interval, 0.0)
    return min(settings.max_inversion_steps, max(1, math.ceil(t_s / settings.inversion_stride)))


def timestep_range(iteration: int, iterations: int, settings: ISMSettings) -> tuple[int, int]:
    """The timestep range of ``iteration``: the warm-up range first, then the full one."""
    return settings.warmup_timesteps if iteration < settings.warmup_fraction * iterations else settings.timesteps


class ISMGuidance:
    """ISM on an SD3-family model: renders normal maps of the garment, encodes them with the VAE and
    returns a surrogate loss carrying the ISM gradient (see :meth:`loss`).

    The text embeddings are computed once, here; the text encoders are not kept.
    """

    def __init__(self, pipeline, prompt: str, negative_prompt: str = "", settings: ISMSettings | None = None,
                 seed: int = 0) -> None:
        self.settings = settings or ISMSettings()
        self.transformer = pipeline.transformer.requires_grad_(False)
        self.vae = pipeline.vae.requires_grad_(False)
        self.device = self.transformer.device
        self.dtype = self.transformer.dtype
        config = pipeline.scheduler.config
        self.shift = float(config.get("shift", 1.0))
        self.train_timesteps = int(config.get("num_train_timesteps", 1000))
        with torch.no_grad():
            cond, uncond, pooled, uncond_pooled = pipeline.encode_prompt(
                prompt, None, None, device=self.device, do_classifier_free_guidance=True,
                negative_prompt=negative_prompt)
        self.embeds = torch.cat([uncond, cond]).to(self.dtype)
        self.pooled = torch.cat([uncond_pooled, pooled]).to(self.dtype)
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_pretrained(cls, model_dir: str | Path, prompt: str, negative_prompt: str = "",
                        settings: ISMSettings | None = None, device: str = "cpu", seed: int = 0,
                        dtype: torch.dtype | None = None) -> ISMGuidance:
        """Load a local diffusers SD3 directory (``model_index.json`` and its components).

        Components the directory lacks (often the T5 encoder, which SD3 can run without) load as None.
        """
        model_dir = Path(model_dir)
        index = model_index(model_dir, "model directory", "Stable Diffusion 3 folder (as written by save_pretrained)")
        diffusers = import_diffusers("ISM guidance")
        missing = {name: None for name in ("text_encoder_3", "tokenizer_3", "image_encoder", "feature_extractor")
                   if index.get(name, [None])[0] is None}
        if dtype is None:
            dtype = torch.float16 if str(device).startswith("cuda") else torch.float32
        try:
            pipeline = diffusers.StableDiffusion3Pipeline.from_pretrained(model_dir, dtype=dtype, **missing)
        except (OSError, ValueError) as exc:
            raise InputFileError(f"model directory {str(model_dir)!r} could not be loaded as Stable Diffusion 3: {exc}") from None
        return cls(pipeline.to(device), prompt, negative_prompt, settings, seed)

    def _velocity(self, x: torch.Tensor, sigma: float, conditional: bool) -> torch.Tensor:
        """v(x, sigma) from the transformer, with (both halves of CFG) or without the prompt."""
        n = len(x)
        embeds = self.embeds[1:] if conditional else self.embeds[:1]
        pooled = self.pooled[1:] if conditional else self.pooled[:1]
        timestep = torch.full((n,), sigma * self.train_timesteps, device=self.device, dtype=self.dtype)
        return self.transformer(hidden_states=x.to(self.dtype), timestep=timestep,
                                encoder_hidden_states=embeds.expand(n, -1, -1),
                                pooled_projections=pooled.expand(n, -1), return_dict=False)[0].float()

    def _guided(self, x: torch.Tensor, sigma: float) -> torch.Tensor:
        both = torch.cat([x, x])
        n = len(x)
        timestep = torch.full((2 * n,), sigma * self.train_timesteps, device=self.device, dtype=self.dtype)
        v = self.transformer(hidden_states=both.to(self.dtype), timestep=timestep,
                             encoder_hidden_states=self.embeds.repeat_interleave(n, dim=0),
                             pooled_projections=self.pooled.repeat_interleave(n, dim=0), return_dict=False)[0].float()
        v_uncond, v_cond = v[:n], v[n:]
        return v_uncond + self.settings.guidance_scale * (v_cond - v_uncond)

    def encode(self, images: torch.Tensor) -> torch.Tensor:
        """VAE latents of images in [-1, 1], ``(B, 3, H, W)``, differentiable in the images."""
        config = self.vae.config
        latents = self.vae.encode(images.to(self.device, self.dtype)).latent_dist.mean
        return ((latents - (config.shift_factor or 0.0)) * config.scaling_factor).float()

    def loss(self, vertices: torch.Tensor, faces: torch.Tensor, iteration: int, iterations: int) -> torch.Tensor:
        """A surrogate loss whose gradient with respect to ``vertices`` is the ISM gradient.

        ``vertices`` are in the normalized [-1, 1] frame; views are drawn at random each call.
        """
        s = self.settings
        cameras = random_cameras(s.views, self.rng, s.resolution, s.elevation_deg, s.half_extent)
        images = torch.stack([render_normals(vertices, faces, c)[0] for c in cameras])
        latents = self.encode(images)
        low, high = timestep_range(iteration, iterations, s)
        t = float(self.rng.uniform(low, high))
        t_s = max(t - s.interval, 0.0)
        steps = inversion_steps(t, s)
        grad = ism_gradient(
            latents.detach(), sigma_of_timestep(t_s, self.shift, self.train_timesteps),
            sigma_of_timestep(t, self.shift, self.train_timesteps),
            lambda x, sigma: self._velocity(x, sigma, conditional=False), self._guided, steps, s.weight)
        return ism_surrogate_loss(latents, grad) / s.views


