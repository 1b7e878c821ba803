"""``tailor bench ism``: ISM guidance at SD3.5-medium size, one fit iteration timed, the 600-iteration fit projected.

Speed does not depend on the weights, and none can be downloaded here, so the models are built
from their published architectures, written below: the SD3.5-medium MMDiT-X transformer (2.5 B
parameters), the SD3 VAE, CLIP ViT-L/14 and OpenCLIP ViT-bigG/14 with projections, and the T5-XXL
encoder (``--models tiny`` swaps in toy widths for a CPU run). T5 has no tokenizer here (its
SentencePiece model is a download), so it is timed once on random token ids and the pipeline then
runs without it, padding its 256 tokens with zeros as SD3 does: the transformer sees the same
333 text tokens either way.

The garment is the ``--template`` built for the average Anny body; ``--iterations`` ISM fit
iterations are timed after one that warms up (the fit's own eager loop: ISM cannot be captured in
a CUDA graph). An iteration renders ``views`` normal maps, VAE-encodes them with their graph, runs
the transformer ``k + 1`` times unconditionally on the views (the inversion's k Euler steps and the
target) and once on both guidance halves, then backpropagates through the VAE and the renderer to
the Jacobians. Printed: ``seconds_per_iteration``, of it ``transformer_seconds_per_iteration``,
the median ``unconditional_call_seconds`` and ``guided_call_seconds``, and
``projected_fit_seconds``: 600 iterations, the non-transformer part as measured and the transformer
part from the expected inversion steps of the schedule (Tailor's: the first half draws t from
[500, 980], the rest from [50, 980]), beside Tailor's 12 min 40 s per avatar.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from tailor_warp.bench.texture_diffusion import CLIP_VIT_L, OPENCLIP_BIGG, letter_tokenizer
from tailor_warp.bench.texture_diffusion import TINY as TINY_SDXL

# Published architectures (each component's config.json, defaults left out).
SD35_MEDIUM_TRANSFORMER = {
    "sample_size": 128, "patch_size": 2, "in_channels": 16, "out_channels": 16, "num_layers": 24,
    "attention_head_dim": 64, "num_attention_heads": 24, "joint_attention_dim": 4096, "caption_projection_dim": 1536,
    "pooled_projection_dim": 2048, "pos_embed_max_size": 384, "dual_attention_layers": tuple(range(13)),
    "qk_norm": "rms_norm",
}
SD3_VAE = {
    "in_channels": 3, "out_channels": 3, "latent_channels": 16, "layers_per_block": 2, "sample_size": 1024,
    "block_out_channels": (128, 256, 512, 512), "down_block_types": ("DownEncoderBlock2D",) * 4,
    "up_block_types": ("UpDecoderBlock2D",) * 4, "scaling_factor": 1.5305, "shift_factor": 0.0609,
    "use_quant_conv": False, "use_post_quant_conv": False, "force_upcast": True,
}
T5_XXL_ENCODER = {"d_model": 4096, "d_ff": 10240, "d_kv": 64, "num_heads": 64, "num_layers": 24, "vocab_size": 32128,
                  "feed_forward_proj": "gated-gelu", "relative_attention_num_buckets": 32, "layer_norm_epsilon": 1e-6}
SD3_SCHEDULER = {"num_train_timesteps": 1000, "shift": 3.0}
T5_TOKENS = 256  # the SD3 pipeline's max_sequence_length
TAILOR_SECONDS_PER_AVATAR = 12 * 60 + 40  # the paper's ISM fit time per avatar

TINY = {
    "transformer": {**SD35_MEDIUM_TRANSFORMER, "sample_size": 16, "num_layers": 2, "attention_head_dim": 8, "num_attention_heads": 4,
                    "joint_attention_dim": 32, "caption_projection_dim": 32, "pooled_projection_dim": 64, "pos_embed_max_size": 16,
                    "dual_attention_layers": (0,)},
    "vae": {**SD3_VAE, "block_out_channels": (8, 16), "down_block_types": ("DownEncoderBlock2D",) * 2,
            "up_block_types": ("UpDecoderBlock2D",) * 2, "layers_per_block": 1, "norm_num_groups": 4, "sample_size": 32},
    "text": TINY_SDXL["text"],
    "t5": {**T5_XXL_ENCODER, "d_model": 32, "d_ff": 64, "d_kv": 8, "num_heads": 4, "num_layers": 2, "vocab_size": 100},
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--device", default="cuda", help="cpu, cuda or cuda:N (default: %(default)s)")
    parser.add_argument("--models", choices=("sd35m", "tiny"), default="sd35m", help="model sizes (default: %(default)s)")
    parser.add_argument("--template", default="tshirt", help="garment template (default: %(default)s)")
    parser.add_argument("--iterations", type=int, default=6, help="ISM fit iterations timed (default: %(default)s)")
    parser.add_argument("--resolution", type=int, help="view size in px (default: ISMSettings' 512 for sd35m, 32 for tiny)")


def random_sd3(models: str, device: str, dtype, folder: Path):
    """``(StableDiffusion3Pipeline without T5, T5 encoder)`` of the chosen sizes with random weights."""
    import torch

    from tailor_warp.diffusers_import import import_diffusers

    diffusers = import_diffusers("tailor bench ism")
    from transformers import CLIPTextConfig, CLIPTextModelWithProjection, T5Config, T5EncoderModel

    tokenizer = letter_tokenizer(folder)
    ids = {"bos_token_id": 0, "eos_token_id": 2, "pad_token_id": 1}
    if models == "tiny":
        transformer, vae, t5 = TINY["transformer"], TINY["vae"], TINY["t5"]
        text, text_2 = CLIPTextConfig(**TINY["text"], **ids), CLIPTextConfig(**{**TINY["text"], "projection_dim": 32}, **ids)
    else:
        transformer, vae, t5 = SD35_MEDIUM_TRANSFORMER, SD3_VAE, T5_XXL_ENCODER
        text, text_2 = CLIPTextConfig(**CLIP_VIT_L, **ids), CLIPTextConfig(**OPENCLIP_BIGG, **ids)
    torch.manual_seed(0)
    with torch.device(device):  # initialise on the device: 2.5 B transformer and 4.7 B T5 parameters
        components = {"transformer": diffusers.SD3Transformer2DModel(**transformer), "vae": diffusers.AutoencoderKL(**vae),
                      "text_encoder": CLIPTextModelWithProjection(text), "text_encoder_2": CLIPTextModelWithProjection(text_2)}
        encoder_3 = T5EncoderModel(T5Config(**t5)).to(dtype)
    pipeline = diffusers.StableDiffusion3Pipeline(
        **components, tokenizer=tokenizer, tokenizer_2=tokenizer, text_encoder_3=None, tokenizer_3=None,
        scheduler=diffusers.FlowMatchEulerDiscreteScheduler(**SD3_SCHEDULER))
    return pipeline.to(device, dtype), encoder_3


def expected_inversion_steps(timesteps: tuple[int, int], settings) -> float:
    """The mean of :func:`tailor_warp.fit.ism.inversion_steps` over t uniform in ``timesteps``."""
    from tailor_warp.fit.ism import inversion_steps

    return float(np.mean([inversion_steps(float(t), settings) for t in np.linspace(*timesteps, 20_001)]))


def projected_fit_seconds(iterations: int, other: float, unconditional: float, guided: float, settings) -> float:
    """Seconds of an ``iterations``-long ISM fit: ``other`` (everything but the transformer) per
    iteration, and per iteration ``k + 1`` unconditional calls and one guided call, k the expected
    inversion steps of the iteration's timestep range."""
    warm = int(np.ceil(settings.warmup_fraction * iterations))  # iterations i < fraction * iterations
    calls = (warm * (expected_inversion_steps(settings.warmup_timesteps, settings) + 1)
             + (iterations - warm) * (expected_inversion_steps(settings.timesteps, settings) + 1))
    return iterations * (other + guided) + calls * unconditional


def measure(args: argparse.Namespace) -> dict:
    import dataclasses

    import torch

    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.fit.ism import ISMGuidance, ISMSettings
    from tailor_warp.garments import build_garment
    from tailor_warp.spec import GarmentSpec

    device = args.device
    cuda = device.startswith("cuda")
    dtype = torch.bfloat16 if cuda else torch.float32

    def sync() -> None:
        if cuda:
            torch.cuda.synchronize(device)

    body = build_body()
    garment = build_garment(args.template, body, device=device)
    settings = ISMSettings(resolution=args.resolution or (ISMSettings().resolution if args.models == "sd35m" else 32))
    with tempfile.TemporaryDirectory(prefix="tailor-bench-") as scratch:
        started = time.perf_counter()
        pipeline, t5 = random_sd3(args.models, device, dtype, Path(scratch))
        sync()
        build_seconds = time.perf_counter() - started
        started = time.perf_counter()
        with torch.no_grad():
            t5(torch.randint(0, t5.config.vocab_size, (2, T5_TOKENS), device=device))  # prompt and negative prompt
        guide = ISMGuidance(pipeline, "a loose red t-shirt", settings=settings)
        sync()
        text_seconds = time.perf_counter() - started
    del t5
    calls: dict[int, list[float]] = {}  # batch size -> seconds of each transformer call
    forward = guide.transformer.forward

    def timed_forward(*a, **k):
        sync()
        start = time.perf_counter()
        out = forward(*a, **k)
        sync()
        calls.setdefault(len(k["hidden_states"]), []).append(time.perf_counter() - start)
        return out

    guide.transformer.forward = timed_forward
    spec = GarmentSpec(category=garment.category, template=garment.template)
    fit = FitSettings(iterations=1, device=device)
    fit_garment(garment, body, spec, guidance=guide, settings=fit)  # warm-up: kernels, cuDNN's algorithm choice
    calls.clear()
    if cuda:
        torch.cuda.reset_peak_memory_stats(device)
    _, report = fit_garment(garment, body, spec, guidance=guide, settings=dataclasses.replace(fit, iterations=args.iterations))
    per_iteration = report.iterations_seconds / args.iterations
    unconditional, guided = calls.get(settings.views, []), calls.get(2 * settings.views, [])
    transformer = (sum(unconditional) + sum(guided)) / args.iterations
    u, g = statistics.median(unconditional), statistics.median(guided)
    projected = projected_fit_seconds(600, per_iteration - transformer, u, g, settings)
    row = {
        "models": args.models, "garment": args.template, "vertices": len(garment.vertices), "views": settings.views,
        "resolution": settings.resolution, "iterations": args.iterations, "dtype": str(dtype).removeprefix("torch."),
        "seconds_per_iteration": round(per_iteration, 4),
        "transformer_seconds_per_iteration": round(transformer, 4),
        "unconditional_calls": len(unconditional), "guided_calls": len(guided),
        "unconditional_call_seconds": round(u, 4), "guided_call_seconds": round(g, 4),
        "projected_fit_seconds": round(projected, 1),
        "tailor_seconds": TAILOR_SECONDS_PER_AVATAR,
        "build_seconds": round(build_seconds, 2), "text_seconds": round(text_seconds, 3),
        "transformer_parameters": sum(p.numel() for p in guide.transformer.parameters()),
        "device": torch.cuda.get_device_name(device) if cuda else "cpu",
    }
    if cuda:
        row["peak_gib"] = round(torch.cuda.max_memory_allocated(device) / 2**30, 2)
    return row
