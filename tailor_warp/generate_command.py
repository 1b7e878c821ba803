"""``tailor generate "prompt" -o out/NAME``: the main job, one prompt to one layered USD avatar."""

from __future__ import annotations

import argparse
import json
import os


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from tailor_warp.pipeline import DEFAULT_PROMPT

    parser.add_argument("prompt", nargs="?", default=DEFAULT_PROMPT, help=f"what to make (default: {DEFAULT_PROMPT!r})")
    parser.add_argument("-o", "--out", required=True, help="the avatar's output folder (avatar.usda and its layers)")
    parser.add_argument("--seed", type=int, default=0, help="one seed drives everything: same seed, same avatar")
    parser.add_argument("--backend", choices=("rules", "llm"), default="rules", help="prompt parser (default: rules, offline)")
    parser.add_argument("--library", action="append", default=[], metavar="DIR", help="a user template folder (repeatable)")
    parser.add_argument("--guidance", choices=("measure", "ism"), default="measure", help="what drives the fit (default: measure)")
    parser.add_argument("--model", metavar="DIR", help="local SD3 diffusers folder for --guidance ism")
    parser.add_argument("--iters", type=int, help="fit iterations per garment (default: the paper's 600)")
    parser.add_argument("--samples", type=int, help="surface samples per fit iteration (default: 50000 on CUDA, 5000 on the CPU)")
    parser.add_argument("--frames", type=int, help="simcheck frames at 60 fps (default: 120, i.e. 2 s; a verdict needs at least 55)")
    parser.add_argument("--device", help="cpu, cuda or cuda:N (default: CUDA when present)")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes on the CPU: garments fitted side by side, simcheck's drape beside the hair, layers and "
                             "previews (default: 2, or 1 on a one-core machine; ignored on CUDA)")
    parser.add_argument("--fit-one-by-one", action="store_true",
                        help="on CUDA, fit the garments one after another instead of together in one CUDA graph")
    parser.add_argument("--cache", metavar="DIR", help="stage cache folder (default: $TAILOR_CACHE_DIR or ~/.cache/tailor-warp)")
    parser.add_argument("--force", action="store_true", help="recompute every stage, ignoring the cache")
    parser.add_argument("--no-previews", action="store_true", help="skip the PNG previews")
    parser.add_argument("--no-settle", action="store_true",
                        help="deliver the fitted garments as fitted, without hanging them under gravity first")
    parser.add_argument("--hair-density", choices=("preview", "render"), default="preview",
                        help="strands of the groom: preview (20k) or render (100k) (default: preview)")
    parser.add_argument("--texture-backend", choices=("procedural", "diffusers"), default="procedural",
                        help="garment textures: procedural fabrics (default, offline) or diffusers (needs --texture-model)")
    parser.add_argument("--texture-model", metavar="DIR", help="local SDXL + depth ControlNet folder for --texture-backend diffusers")
    parser.add_argument("--usda", action="store_true",
                        help="write every layer as text (.usda) instead of crate (.usdc); later commands keep the format")
    parser.add_argument("--outfit", metavar="NAME",
                        help="add the prompt's garments as outfit NAME of the avatar in --out, fitted to its body "
                             "(the root's 'outfit' variant set; a new folder gets a first outfit called NAME)")
    parser.add_argument("--json", action="store_true", help="print report.json's summary as JSON")


def run(args: argparse.Namespace) -> int:
    from tailor_warp.errors import InvalidParameterError
    from tailor_warp.pipeline import GenerateSettings, generate

    if args.texture_backend == "diffusers" and not args.texture_model:  # say so now, not after the fit
        raise InvalidParameterError("--texture-backend diffusers needs --texture-model DIR: a local SDXL + depth ControlNet folder")
    settings = GenerateSettings(
        parse_backend=args.backend, libraries=tuple(args.library), guidance=args.guidance, model_dir=args.model,
        fit_iterations=args.iters, fit_samples=args.samples, sim_frames=args.frames, device=args.device,
        cache_dir=args.cache, force=args.force, previews=not args.no_previews, progress=not args.json,
        settle=not args.no_settle, hair_density=args.hair_density, texture_backend=args.texture_backend,
        texture_model=args.texture_model, layer_format="usda" if args.usda else "usdc", jobs=args.jobs,
        fit_together=not args.fit_one_by_one,
    )
    if args.outfit is not None:
        from tailor_warp.outfit import generate_outfit

        summary = generate_outfit(args.prompt, args.out, args.outfit, seed=args.seed, settings=settings)
    else:
        summary = generate(args.prompt, args.out, seed=args.seed, settings=settings)
    if args.json:
        keys = ("prompt", "seed", "ready", "fit_failures", "avatar", "outfit", "seconds", "cached")
        print(json.dumps({k: summary[k] for k in keys if k in summary}))
    return 0 if summary["ready"] else 3
