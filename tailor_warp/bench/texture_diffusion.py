"""``tailor bench texture-diffusion``: the diffusers texture backend timed on SDXL-size models with random weights.

Speed does not depend on the weights, and none can be downloaded here, so the models are built
from their published architectures, written below: the SDXL base 1.0 UNet, the SDXL depth
ControlNet (``diffusers/controlnet-depth-sdxl-1.0``), the SDXL VAE, CLIP ViT-L/14 and OpenCLIP
ViT-bigG/14 text encoders (``--models tiny`` swaps in toy widths for a CPU smoke run). The garment
is the ``--template`` built for the average Anny body, which occludes it.

Printed: ``seconds_per_step`` (one synchronized denoising step of all views: ControlNet and UNet on
both guidance halves with the symmetric local attention, the UV latent merge, the DDIM update;
median of ``--timed-steps`` after a warm-up step), ``merge_seconds`` (the bake and re-projection
part of it), and ``seconds`` (the whole garment at the paper's settings: render, text, every step,
decode, bake). ``--attention default`` times diffusers' own per-view attention instead, for the
cost of the joint biased attention.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

# Published architectures (the config.json of each component, defaults left out).
SDXL_UNET = {
    "sample_size": 128, "in_channels": 4, "out_channels": 4, "layers_per_block": 2, "block_out_channels": (320, 640, 1280),
    "down_block_types": ("DownBlock2D", "CrossAttnDownBlock2D", "CrossAttnDownBlock2D"),
    "up_block_types": ("CrossAttnUpBlock2D", "CrossAttnUpBlock2D", "UpBlock2D"),
    "attention_head_dim": (5, 10, 20), "transformer_layers_per_block": (1, 2, 10), "cross_attention_dim": 2048,
    "use_linear_projection": True, "addition_embed_type": "text_time", "addition_time_embed_dim": 256,
    "projection_class_embeddings_input_dim": 2816,
}
SDXL_DEPTH_CONTROLNET = {
    "in_channels": 4, "layers_per_block": 2, "block_out_channels": (320, 640, 1280),
    "down_block_types": ("DownBlock2D", "CrossAttnDownBlock2D", "CrossAttnDownBlock2D"),
    "attention_head_dim": (5, 10, 20), "transformer_layers_per_block": (1, 2, 10), "cross_attention_dim": 2048,
    "use_linear_projection": True, "addition_embed_type": "text_time", "addition_time_embed_dim": 256,
    "projection_class_embeddings_input_dim": 2816, "conditioning_embedding_out_channels": (16, 32, 96, 256),
}
SDXL_VAE = {
    "in_channels": 3, "out_channels": 3, "latent_channels": 4, "layers_per_block": 2, "sample_size": 1024,
    "block_out_channels": (128, 256, 512, 512), "down_block_types": ("DownEncoderBlock2D",) * 4,
    "up_block_types": ("UpDecoderBlock2D",) * 4, "scaling_factor": 0.13025, "force_upcast": True,
}
CLIP_VIT_L = {"hidden_size": 768, "intermediate_size": 3072, "num_attention_heads": 12, "num_hidden_layers": 12,
              "projection_dim": 768, "hidden_act": "quick_gelu", "vocab_size": 49408, "max_position_embeddings": 77}
OPENCLIP_BIGG = {"hidden_size": 1280, "intermediate_size": 5120, "num_attention_heads": 20, "num_hidden_layers": 32,
                 "projection_dim": 1280, "hidden_act": "gelu", "vocab_size": 49408, "max_position_embeddings": 77}
SDXL_SCHEDULER = {"beta_start": 0.00085, "beta_end": 0.012, "beta_schedule": "scaled_linear", "steps_offset": 1,
                  "timestep_spacing": "leading", "num_train_timesteps": 1000, "prediction_type": "epsilon"}

# Toy widths of the same architecture, for a CPU run of this benchmark.
_TINY_BLOCKS = {"block_out_channels": (32, 64), "layers_per_block": 1, "down_block_types": ("DownBlock2D", "CrossAttnDownBlock2D"),
                "attention_head_dim": (2, 4), "transformer_layers_per_block": (1, 1), "cross_attention_dim": 64,
                "projection_class_embeddings_input_dim": 80, "addition_time_embed_dim": 8}
TINY = {
    "unet": {**SDXL_UNET, **_TINY_BLOCKS, "sample_size": 16, "up_block_types": ("CrossAttnUpBlock2D", "UpBlock2D")},
    "controlnet": {**SDXL_DEPTH_CONTROLNET, **_TINY_BLOCKS, "conditioning_embedding_out_channels": (16, 32)},
    "vae": {**SDXL_VAE, "block_out_channels": (32, 64), "down_block_types": ("DownEncoderBlock2D",) * 2,
            "up_block_types": ("UpDecoderBlock2D",) * 2, "sample_size": 32},
    "text": {"hidden_size": 32, "intermediate_size": 37, "num_attention_heads": 4, "num_hidden_layers": 2,
             "projection_dim": 32, "vocab_size": 1000, "max_position_embeddings": 77},
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--device", default="cuda", help="cpu, cuda or cuda:N (default: %(default)s)")
    parser.add_argument("--models", choices=("sdxl", "tiny"), default="sdxl", help="model sizes (default: %(default)s)")
    parser.add_argument("--template", default="tshirt", help="garment template (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=30, help="denoising steps of the whole-garment run (default: %(default)s)")
    parser.add_argument("--views", type=int, default=6, help="views around the equator (default: %(default)s)")
    parser.add_argument("--resolution", type=int, help="view size in px (default: 1024 for sdxl, 32 for tiny)")
    parser.add_argument("--texture-size", type=int, default=1024, help="albedo texels per side (default: %(default)s)")
    parser.add_argument("--timed-steps", type=int, default=3, help="steps timed one by one (default: %(default)s)")
    parser.add_argument("--attention", choices=("symmetric", "default"), default="symmetric",
                        help="symmetric local attention, or diffusers' own per-view attention (default: %(default)s)")
    parser.add_argument("--no-garment", action="store_true", help="time the steps only, not the whole garment")


def letter_tokenizer(folder: Path):
    """A CLIP tokenizer over single letters, its files written under ``folder``: nothing to download,
    and enough for models with random weights, where the text does not matter."""
    from transformers import CLIPTokenizer

    vocab = {"<|startoftext|>": 0, "!": 1, "<|endoftext|>": 2, ",</w>": 3}
    for ch in "abcdefghijklmnopqrstuvwxyz":
        vocab[ch] = len(vocab)
        vocab[ch + "</w>"] = len(vocab)
    (folder / "vocab.json").write_text(json.dumps(vocab))
    (folder / "merges.txt").write_text("#version: 0.2\n")
    return CLIPTokenizer(str(folder / "vocab.json"), str(folder / "merges.txt"), pad_token="!", model_max_length=77)


def random_pipeline(models: str, device: str, dtype, folder: Path):
    """A ``StableDiffusionXLControlNetPipeline`` of the chosen sizes with random weights (tokenizer
    files written under ``folder``: a character vocabulary, the text itself does not matter here)."""
    import torch

    from tailor_warp.diffusers_import import import_diffusers

    diffusers = import_diffusers("tailor bench texture-diffusion")
    from transformers import CLIPTextConfig, CLIPTextModel, CLIPTextModelWithProjection

    tokenizer = letter_tokenizer(folder)
    ids = {"bos_token_id": 0, "eos_token_id": 2, "pad_token_id": 1}
    if models == "tiny":
        unet, controlnet, vae = TINY["unet"], TINY["controlnet"], TINY["vae"]
        text, text_2 = CLIPTextConfig(**TINY["text"], **ids), CLIPTextConfig(**TINY["text"], **ids)
    else:
        unet, controlnet, vae = SDXL_UNET, SDXL_DEPTH_CONTROLNET, SDXL_VAE
        text, text_2 = CLIPTextConfig(**CLIP_VIT_L, **ids), CLIPTextConfig(**OPENCLIP_BIGG, **ids)
    torch.manual_seed(0)
    with torch.device(device):  # initialise on the device: the SDXL UNet has 2.6 B parameters
        models = {"vae": diffusers.AutoencoderKL(**vae), "text_encoder": CLIPTextModel(text),
                  "text_encoder_2": CLIPTextModelWithProjection(text_2), "unet": diffusers.UNet2DConditionModel(**unet),
                  "controlnet": diffusers.ControlNetModel(**controlnet)}
    pipeline = diffusers.StableDiffusionXLControlNetPipeline(
        **models, tokenizer=tokenizer, tokenizer_2=tokenizer, scheduler=diffusers.EulerDiscreteScheduler(**SDXL_SCHEDULER))
    return pipeline.to(device, dtype)


def measure(args: argparse.Namespace) -> dict:
    import torch

    from tailor_warp.body import build_body
    from tailor_warp.garments import build_garment
    from tailor_warp.texture import diffusion
    from tailor_warp.texture.diffusion import DiffusionSettings, LocalAttentionSettings

    device = args.device
    cuda = device.startswith("cuda")
    dtype = torch.float16 if cuda else torch.float32
    resolution = args.resolution or (1024 if args.models == "sdxl" else 32)
    body = build_body()
    garment = build_garment(args.template, body)
    mesh = (garment.vertices, garment.faces, garment.uv, garment.uv_faces)
    occluders = [(body.vertices, body.faces)]
    attention = LocalAttentionSettings() if args.attention == "symmetric" else None
    settings = DiffusionSettings(steps=args.steps, views=args.views, resolution=resolution, texture_size=args.texture_size,
                                 attention=attention)

    def sync() -> None:
        if cuda:
            torch.cuda.synchronize(device)

    with tempfile.TemporaryDirectory(prefix="tailor-bench-") as scratch:
        started = time.perf_counter()
        pipeline = random_pipeline(args.models, device, dtype, Path(scratch))
        sync()
        build_seconds = time.perf_counter() - started

    views = diffusion._view_geometry(pipeline, *mesh, settings, occluders)
    denoiser = diffusion._Denoiser(pipeline, views, "a red plaid flannel shirt", settings, symmetric=True)
    timesteps = denoiser.timesteps()
    latents = denoiser.consistent_noise(torch.Generator().manual_seed(0))
    step_times, merge_times = [], []
    for index in range(args.timed_steps + 1):  # the first step warms up (kernel selection, bake plan)
        sync()
        started = time.perf_counter()
        latents = denoiser.denoise(latents, timesteps[index:index + 1])
        sync()
        step_times.append(time.perf_counter() - started)
        x0 = latents.float()
        started = time.perf_counter()
        denoiser._merged(x0)
        sync()
        merge_times.append(time.perf_counter() - started)
    row = {
        "backend": "diffusers",
        "models": args.models,
        "garment": args.template,
        "texels": args.texture_size**2,
        "views": args.views,
        "resolution": resolution,
        "attention": args.attention,
        "seconds_per_step": round(statistics.median(step_times[1:]), 4),
        "merge_seconds": round(statistics.median(merge_times[1:]), 4),
        "build_seconds": round(build_seconds, 2),
        "device": torch.cuda.get_device_name(device) if cuda else "cpu",
    }
    if not args.no_garment:
        sync()
        started = time.perf_counter()
        diffusion.diffusion_texture(pipeline, *mesh, "a red plaid flannel shirt", settings=settings, occluders=occluders)
        sync()
        row["steps"] = args.steps
        row["seconds"] = round(time.perf_counter() - started, 3)
    if cuda:
        row["peak_gib"] = round(torch.cuda.max_memory_allocated(device) / 2**30, 2)
    return row
