"""``tailor fit``: fit one template to an avatar's body and add (or replace) its garment layer.

    tailor fit --avatar out/avatar.usda --template tshirt [--library DIR] [--spec JSON]
               [--guidance measure|ism] [--model DIR] [--iters N] [--samples N]

The garment is built fresh from the template for the avatar's body (so running the command again
gives the same garment, not a refit of a refit), fitted, settled on the body when the fit passed
(its pattern flattened again and hung under gravity until it rests, :mod:`tailor_warp.sim.settle`;
``--no-settle`` skips it), and written as ``garments/<id>.usdc`` (a payload of the avatar);
the fit report goes into ``report.json`` beside the avatar under ``fit.<id>``. A fit that fails a
check (:mod:`tailor_warp.fit.verdict`) leaves the avatar as it was (its earlier ``<id>`` layer and
settle report stay): the failed garment is written beside it, to be looked at, as
``garments/<id>.failed.usdc`` (in no payload; ``fit.<id>.layer`` names it), and the command exits
3 with one line per failed check on stderr. ``--spec`` is a
JSON object (inline or a file) holding a garment spec (``{"fit": {"length": "knee"}}``; template
and category default to the template's) or a whole avatar spec, whose garment of that template is
used. ``--guidance ism`` needs ``--model``, a local diffusers Stable Diffusion 3 folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--avatar", required=True, metavar="PATH", help="avatar.usda written by 'tailor body'")
    parser.add_argument("--template", required=True, metavar="NAME", help="template name (see 'tailor templates list')")
    parser.add_argument("--library", action="append", default=[], metavar="DIR", help="a user template library (repeatable)")
    parser.add_argument("--spec", metavar="JSON", help="garment or avatar spec: inline JSON or a .json file")
    parser.add_argument("--guidance", choices=("measure", "ism"), default="measure",
                        help="what drives the shape: measurement targets (default, offline) or ISM on --model")
    parser.add_argument("--model", metavar="DIR", help="local diffusers Stable Diffusion 3 folder (for --guidance ism)")
    parser.add_argument("--prompt", help="text for ISM (default: the spec's geometry description or description)")
    parser.add_argument("--iters", type=int, default=600, metavar="N", help="optimization iterations (default 600)")
    parser.add_argument("--samples", type=int, metavar="N", help="surface samples per iteration (default: 50000 on CUDA, 5000 on the CPU)")
    parser.add_argument("--id", metavar="ID", help="garment name in the avatar (default: the template name)")
    parser.add_argument("--device", help="cpu, cuda or cuda:N (default: CUDA when available)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the samples and views")
    parser.add_argument("--no-settle", action="store_true",
                        help="write the garment as fitted, without the settle drape under gravity (tailor_warp.sim.settle)")


def run(args: argparse.Namespace) -> int:
    from tailor_warp.body import read_body
    from tailor_warp.devices import resolve_device
    from tailor_warp.errors import InvalidParameterError
    from tailor_warp.fit import FitSettings, fit_garment
    from tailor_warp.garments import build_garment, find_template
    from tailor_warp.report_file import update_report
    from tailor_warp.sim.fabrics import fabric_named
    from tailor_warp.usd.garment import write_garment_layer

    info = find_template(args.template, args.library)  # an unknown name fails before anything is read
    spec = garment_spec(args.spec, info.name, info.category)
    if args.guidance == "ism" and not args.model:
        raise InvalidParameterError("--guidance ism needs --model DIR: a local diffusers Stable Diffusion 3 folder")
    device = resolve_device(args.device)
    settings = FitSettings(iterations=args.iters, samples=args.samples, seed=args.seed, device=device)
    body = read_body(args.avatar)
    garment = build_garment(info.name, body, info.cut_words(spec.fit) or None, library_dirs=args.library, name=args.id,
                            device=device)  # cut to the spec's words, as generate cuts it
    guidance: Any = "measure"
    if args.guidance == "ism":
        from tailor_warp.fit.ism import ISMGuidance

        prompt = args.prompt or spec.geometry_description or spec.description or info.description or info.name
        guidance = ISMGuidance.from_pretrained(args.model, prompt, device=device, seed=args.seed)
    fitted, report = fit_garment(garment, body, spec, guidance=guidance, settings=settings, progress=True)
    report_path = Path(args.avatar).parent / "report.json"
    if not args.no_settle and report.passed:  # a failed fit is written as fitted, to be looked at, not hung
        from tailor_warp.sim.settle import settle

        [fitted], settled = settle(body, [fitted], device=device)
        update_report(report_path, "settle", settled.to_dict(), item=fitted.name)
    if not report.passed:  # a failed check: exit 3, every failed measure on its own line
        layer = write_failed_garment(args.avatar, fitted)
        update_report(report_path, "fit", {**report.to_dict(), "layer": str(layer)}, item=fitted.name)
        for line in report.failures():
            print(f"tailor fit: {fitted.name} failed: {line}", file=sys.stderr)
        print(f"tailor fit: {fitted.name} written to {layer}, not into the avatar", file=sys.stderr)
        return 3
    layer = write_garment_layer(args.avatar, fitted, fabric=fabric_named(fitted.fabric))
    update_report(report_path, "fit", report.to_dict(), item=fitted.name)
    log.info("wrote %s (%d vertices) in %.1f s: %.3f %% of samples deeper than 2 mm, %s", layer, report.vertices,
             report.seconds, 100 * report.penetration_share,
             ", ".join(f"{t.kind} off by {t.error_cm:.2f} cm" for t in report.targets) or "no targets")
    return 0


def write_failed_garment(avatar: str, garment) -> Path:
    """``garments/<id>.failed.usdc`` (in the avatar's layer format) beside ``avatar``: the failed garment
    on its own (over the body layer it binds to), in no payload, so the avatar keeps whatever it had
    (a failed refit never replaces a garment that passed)."""
    from tailor_warp.atomic import ensure_writable_dir
    from tailor_warp.usd.garment import BODY_STEM, GARMENT_DIR, garment_id, garment_stage
    from tailor_warp.usd.materials import albedo_file
    from tailor_warp.usd.stage import export_with_sublayers, layer_file, sublayer_named

    ident = garment_id(garment.name)
    folder = ensure_writable_dir(Path(avatar).parent / GARMENT_DIR)
    return export_with_sublayers(garment_stage(garment, f"./textures/{albedo_file(ident)}"),
                                 folder / layer_file(avatar, f"{ident}.failed"),
                                 [f"../{name}" for name in sublayer_named(avatar, BODY_STEM)])


def garment_spec(text: str | None, template: str, category: str):
    """The ``GarmentSpec`` that ``--spec`` names (inline JSON or a file), defaulting to the template's."""
    from tailor_warp.errors import InputFileError, InvalidParameterError, unknown_name_error
    from tailor_warp.spec import AvatarSpec, GarmentSpec

    if not text:
        return GarmentSpec(category=category, template=template)
    if text.lstrip().startswith("{"):
        source, raw = "--spec", text
    else:
        path = Path(text)
        if not path.is_file():
            raise InputFileError(f"spec file {text!r} does not exist: expected inline JSON or a .json file")
        source, raw = str(path), path.read_text()
    try:
        data = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"spec {source} is not valid JSON ({exc}): expected a JSON object") from None
    if not isinstance(data, dict):
        raise InvalidParameterError(f"spec {source} is a {type(data).__name__}: expected a JSON object")
    if "garments" in data:
        avatar = AvatarSpec.from_dict(data)
        for g in avatar.garments:
            if g.template == template:
                return g
        raise InvalidParameterError(f"avatar spec {source} has no garment of template {template!r}: "
                                    f"expected one of {[g.template for g in avatar.garments]}")
    names = {f.name for f in dataclasses.fields(GarmentSpec)}
    for key in data:
        if key not in names:
            raise unknown_name_error("garment spec field", key, names)
    fields = {"category": category, "template": template, **data}
    if fields["template"] != template:
        raise InvalidParameterError(f"spec {source} is for template {fields['template']!r}: expected {template!r} (--template)")
    return AvatarSpec.from_dict({"garments": [fields]}).garments[0]  # validated as any spec from JSON
