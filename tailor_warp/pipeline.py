"""``generate()``: one prompt (or spec) and a seed in, one avatar folder out.

parse -> body -> garments (templates built on the body) -> fit -> texture -> simcheck -> USD layers ->
previews -> report.json. Each stage's result is kept in a content-keyed cache
(:mod:`tailor_warp.cache`), so re-running with only one garment's spec changed rebuilds that
garment alone and reuses the body and the other garments.

With ``GenerateSettings.jobs`` above 1 on the CPU (Warp's CPU kernels run on one core), spawned
helper processes compute what does not wait on the rest: every garment's fit after the first,
beside the first, and simcheck's drape beside the texture, the hair, the layers and the previews
(only the drape layer and the verdict wait for it). While helpers run, torch keeps to one thread
in each process: idle OpenMP threads spin, and on a machine with a core a process they would
take the other process's core. A helper writes its stage entry into the cache like the
pipeline itself, so the results are the ones a single process computes. On CUDA there are no
helpers; the garments' fits iterate together instead (``GenerateSettings.fit_together``). The
texture stage's garments and the previews' views are drawn in threads, on the cores the helpers
leave this process.

The output folder is written whole into a temporary folder beside it and renamed into place, so a
failed run leaves the previous avatar (if any) untouched and never a half-written one.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import logging
import os
import pickle
import shutil
import time
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from functools import cache, partial
from multiprocessing import get_context
from pathlib import Path
from typing import Any, TypeVar

from tailor_warp import __version__
from tailor_warp.atomic import ensure_writable_dir, write_json_atomic
from tailor_warp.cache import body_key, cached_stage, fit_key, garment_key, is_cached, package_versions, settle_key, simcheck_key
from tailor_warp.errors import InvalidParameterError, check_range
from tailor_warp.gpu_busy import span
from tailor_warp.spec import AvatarSpec, GarmentSpec
from tailor_warp.template_library import find_template

log = logging.getLogger(__name__)

DEFAULT_PROMPT = "A young woman with long brown hair, wearing a red t-shirt and blue jeans"
DEFAULT_CACHE_DIR = Path(os.environ.get("TAILOR_CACHE_DIR", Path.home() / ".cache" / "tailor-warp"))

T = TypeVar("T")


@dataclasses.dataclass(frozen=True)
class GenerateSettings:
    """What ``generate`` runs with, beyond the prompt: backends, sizes and the cache.

    ``fit_iterations`` and ``fit_samples`` default to the fit's own: 600 iterations, and the
    paper's 50 000 samples on CUDA or 5 000 on the CPU (``FitSettings.samples_on``); ``sim_frames`` defaults to simcheck's 2 s at 60 fps. ``cache_dir=None`` uses ``TAILOR_CACHE_DIR`` or
    ``~/.cache/tailor-warp``; ``force`` recomputes every stage.
    """

    parse_backend: str = "rules"
    libraries: tuple[str, ...] = ()
    guidance: str = "measure"
    model_dir: str | None = None
    fit_iterations: int | None = None
    fit_samples: int | None = None
    sim_frames: int | None = None
    settle: bool = True  # hang the fitted garments under gravity and deliver them settled (see _settle)
    hair_density: str = "preview"  # strand count of the groom: preview (20k) or render (100k)
    texture_backend: str = "procedural"  # garment textures: procedural fabrics or "diffusers" (needs texture_model)
    texture_model: str | None = None  # local SDXL + depth ControlNet folder for the diffusers backend
    device: str | None = None
    cache_dir: str | None = None
    force: bool = False
    previews: bool = True
    progress: bool = True
    layer_format: str = "usdc"  # the layers with bulk data as crate (usdc) or text (usda); the root is always text
    # processes on the CPU: the pipeline's own and jobs - 1 helpers (see the module docstring);
    # ignored on CUDA, where the stages are short and one process keeps the GPU
    jobs: int = 1
    # on CUDA, the garments not yet cached are fitted together (tailor_warp.fit.fit_garments): one
    # CUDA graph runs every garment's iteration; the measure guidance only, ISM keeps one model at a time
    fit_together: bool = True


def generate(prompt: str | AvatarSpec, out_dir: Path | str, seed: int = 0,
             settings: GenerateSettings | None = None, **overrides: Any) -> dict[str, Any]:
    """Generate one avatar into ``out_dir``; returns the summary that is also ``report.json``.

    ``prompt`` is free text (parsed with ``settings.parse_backend``) or a ready ``AvatarSpec``.
    Keyword ``overrides`` replace fields of ``settings`` (``generate(p, out, force=True)``).
    The summary's ``ready`` says whether every garment passed simcheck.
    """
    settings = dataclasses.replace(settings or GenerateSettings(), **overrides)
    check_range("generate", "jobs", settings.jobs, 1, 64)
    out_dir = Path(out_dir)
    ensure_writable_dir(out_dir.parent)
    cache_dir = Path(settings.cache_dir) if settings.cache_dir else DEFAULT_CACHE_DIR
    seconds: dict[str, float] = {}
    hits: dict[str, bool] = {}

    def stage(name: str, run: Callable[[], T]) -> T:
        started = time.perf_counter()
        with span(name):
            result = run()
        seconds[name] = round(time.perf_counter() - started, 3)
        mine = [hit for entry, hit in hits.items() if entry.split(":")[0] == name]
        cached = f" ({sum(mine)} of {len(mine)} cached)" if any(mine) else ""
        log.info("%-9s %6.1f s%s", name, seconds[name], cached)
        return result

    helpers = _Helpers(settings)
    helpers.start()
    try:
        summary = _generated(prompt, out_dir, seed, settings, cache_dir, stage, seconds, hits, helpers)
    except BaseException:
        helpers.close(wait=False)  # a helper still computing finishes its cache entry on its own
        raise
    helpers.close(wait=True)
    return summary


def _generated(prompt: str | AvatarSpec, out_dir: Path, seed: int, settings: GenerateSettings, cache_dir: Path,
               stage: Callable[[str, Callable[[], Any]], Any], seconds: dict[str, float], hits: dict[str, bool],
               helpers: _Helpers) -> dict[str, Any]:
    """``generate``'s stages in order, timed by ``stage``, with ``helpers`` for what can run beside them."""
    spec, warnings = stage("parse", lambda: _spec(prompt, seed, settings))
    for warning in warnings:
        log.warning("parse: %s", warning)

    body_inputs = body_key(spec.body)
    body = stage("body", lambda: _cached(cache_dir, "body", body_inputs, partial(_built_body, spec), settings, hits))

    designs = [find_template(g.template, settings.libraries).cut_words(g.fit) for g in spec.garments]
    garment_keys = [garment_key(g, design, settings.libraries, body_inputs, settings.device or "cpu")
                    for g, design in zip(spec.garments, designs)]
    garment_entries = [(f"garments:{g.template}", key, partial(_built_garment, g, design, body, settings))
                       for g, design, key in zip(spec.garments, designs, garment_keys)]
    garments = stage("garments", lambda: helpers.cached_all(cache_dir, garment_entries, settings, hits))

    fit_settings = _fit_settings(settings, spec.seed)
    fit_keys = [fit_key(g, key, settings.guidance, settings.model_dir, fit_settings) for g, key in zip(spec.garments, garment_keys)]
    fit_entries = _fit_entries(cache_dir, spec.garments, garments, body, fit_keys, fit_settings, settings, helpers)
    fits = stage("fit", lambda: helpers.cached_all(cache_dir, fit_entries, settings, hits))
    fitted, layering = stage("layering", lambda: _layered(spec.garments, [garment for garment, _ in fits], settings))
    settled_key = settle_key(spec.garments, fit_keys, fit_settings.device) if settings.settle else None
    fitted, settle_report = (stage("settle", lambda: _cached(cache_dir, "settle", settled_key, partial(_settled, fitted, body, settings),
                                                             settings, hits))
                             if settings.settle else (fitted, None))

    from tailor_warp.texture.stage import texture_fabrics

    fabrics = texture_fabrics(spec.garments, spec.seed)  # the fabric the texture settles is the one simcheck drapes
    fitted = [dataclasses.replace(g, fabric=fabric) for g, fabric in zip(fitted, fabrics)]
    sim_key = simcheck_key(fabrics, fit_keys, settings.sim_frames, fit_settings.device, settled_key)
    sim_later = helpers.cached_later(cache_dir, "simcheck", sim_key, partial(_simchecked, fitted, body, helpers.settings), settings, hits)

    def simulated():
        with span("simcheck"):  # a helper's simcheck shows as this process waiting
            sim, took = sim_later()
        seconds["simcheck"] = round(took, 3)
        log.info("%-9s %6.1f s%s", "simcheck", seconds["simcheck"], " (1 of 1 cached)" if hits["simcheck"] else "")
        return sim

    with helpers.one_torch_thread():
        textures = stage("texture", lambda: _texture(cache_dir, spec, body, fitted, settled_key or fit_keys, settings, hits,
                                                     helpers.free_cores()))
        hair = stage("hair", lambda: _hair(cache_dir, spec, body_inputs, body, fitted, settled_key or fit_keys, fit_settings.device,
                                           settings, hits))
        summary, sim = _write_avatar(out_dir, spec, body, fitted, [r for _, r in fits], layering, simulated, settings, seconds,
                                     hits, warnings, settle_report, hair, textures, helpers.free_cores())
    for name in ("usd", "previews"):
        log.info("%-9s %6.1f s", name, seconds[name])
    log.info("%s: %s -> %s", "READY" if summary["ready"] else "NOT READY", spec.prompt or "(spec)", out_dir / "avatar.usda")
    for failure in sim.report.failures():
        log.warning("simcheck: %s", failure)
    for failure in summary["fit_failures"]:
        log.warning("fit: %s", failure)
    return summary


def _spec(prompt: str | AvatarSpec, seed: int, settings: GenerateSettings) -> tuple[AvatarSpec, list[str]]:
    if isinstance(prompt, AvatarSpec):
        return dataclasses.replace(prompt, seed=seed), []
    from tailor_warp.parse import parse_prompt

    result = parse_prompt(prompt, settings.parse_backend, libraries=settings.libraries)
    return dataclasses.replace(result.spec, seed=seed), list(result.warnings)


def _cached(cache_dir: Path, entry_name: str, key: dict, compute: Callable[[], Any], settings: GenerateSettings,
            hits: dict[str, bool]) -> Any:
    """``compute()``'s result through the stage cache.

    ``entry_name`` is ``stage`` or ``stage:item``; ``hits[entry_name]`` records whether it was reused.
    """
    result, hits[entry_name], _ = _cache_entry(cache_dir, entry_name, key, compute, settings.force)
    return result


def _cache_entry(cache_dir: Path, entry_name: str, key: dict, compute: Callable[[], Any], force: bool) -> tuple[Any, bool, float]:
    """``compute()``'s result through the stage cache (pickled: the cache is local and ours), whether
    the cache served it, and the seconds that took; a helper process runs this as it is."""
    started = time.perf_counter()

    def store(folder: Path) -> None:
        with open(folder / "result.pickle", "wb") as f:
            pickle.dump(compute(), f, protocol=pickle.HIGHEST_PROTOCOL)

    entry, hit = cached_stage(cache_dir, entry_name.split(":")[0], key, store, force=force)
    with open(entry / "result.pickle", "rb") as f:
        return pickle.load(f), hit, time.perf_counter() - started


class _Helpers:
    """``jobs - 1`` spawned processes (none on CUDA) that compute stage entries beside the pipeline.

    :meth:`start` spawns them and has them import the stages' packages while the body is built.
    ``settings`` is what the helpers' computations run with: without progress bars, which would
    cross the pipeline's own.
    """

    def __init__(self, settings: GenerateSettings):
        from tailor_warp.devices import resolve_device

        self.workers = settings.jobs - 1 if resolve_device(settings.device) == "cpu" else 0
        self.settings = dataclasses.replace(settings, progress=False) if self.workers else settings
        self._pool: ProcessPoolExecutor | None = None
        self._submitted: list[Future] = []

    def cached_later(self, cache_dir: Path, entry_name: str, key: dict, compute: Callable[[], Any], settings: GenerateSettings,
                     hits: dict[str, bool]) -> Callable[[], tuple[Any, float]]:
        """A call returning ``_cached``'s result and the seconds it took: computed by a helper from now
        on when there is one and the entry is not cached, else in this process when called."""
        future: Future | None = None
        if self._pool is not None and (settings.force or not is_cached(cache_dir, entry_name.split(":")[0], key)):
            future = self._pool.submit(_cache_entry, cache_dir, entry_name, key, compute, settings.force)
            self._submitted.append(future)

        def collect() -> tuple[Any, float]:
            result, hits[entry_name], seconds = (future.result() if future is not None
                                                 else _cache_entry(cache_dir, entry_name, key, compute, settings.force))
            return result, seconds

        return collect

    def cached_all(self, cache_dir: Path, entries: list[tuple[str, dict, Callable[[], Any]]], settings: GenerateSettings,
                   hits: dict[str, bool]) -> list[Any]:
        """``_cached`` of every ``(entry_name, key, compute)``: the first here, the others by the helpers meanwhile."""
        later = [self.cached_later(cache_dir, *entry, settings, hits) for entry in entries[1:]]
        with self.one_torch_thread():
            first = [_cached(cache_dir, *entries[0], settings, hits)] if entries else []
        return first + [collect()[0] for collect in later]

    @contextlib.contextmanager
    def one_torch_thread(self) -> Iterator[None]:
        """torch on one thread in this process while a helper is computing (the module docstring says why)."""
        if all(future.done() for future in self._submitted):
            yield
            return
        import torch

        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            yield
        finally:
            torch.set_num_threads(threads)

    def free_cores(self) -> int:
        """The cores this process may keep busy beside the helpers, which take one each."""
        return max(1, (os.cpu_count() or 1) - self.workers)

    def start(self) -> None:
        if self.workers:
            import warp as wp

            self._pool = ProcessPoolExecutor(self.workers, mp_context=get_context("spawn"), initializer=_helper_started,
                                             initargs=(logging.getLogger().level, wp.config.log_level))

    def close(self, wait: bool) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)


def _helper_started(level: int, warp_level: int) -> None:
    """A helper process logs as its parent (the root logger's level and Warp's), runs torch on one
    thread, and imports what the stages it may be given import."""
    import torch
    import warp as wp

    torch.set_num_threads(1)
    logging.basicConfig(level=level, format="%(message)s")
    wp.config.log_level = warp_level
    for module in ("tailor_warp.garments", "tailor_warp.fit", "tailor_warp.sim.simcheck"):
        importlib.import_module(module)


def _built_body(spec: AvatarSpec):
    from tailor_warp.body import build_body

    return build_body(spec.body)


def _built_garment(garment: GarmentSpec, design: dict[str, Any], body, settings: GenerateSettings):
    from tailor_warp.garments import build_garment

    built = build_garment(garment.template, body, design=design or None, library_dirs=settings.libraries,
                          device=settings.device or "cpu")
    return dataclasses.replace(built, fabric=garment.material)


def _fit_settings(settings: GenerateSettings, seed: int):
    from tailor_warp.devices import resolve_device
    from tailor_warp.fit import FitSettings

    # resolved, so that the cache key (which holds these settings) tells a CPU fit from a CUDA one
    values: dict[str, Any] = {"seed": seed, "device": resolve_device(settings.device)}
    if settings.fit_iterations is not None:
        values["iterations"] = settings.fit_iterations
    if settings.fit_samples is not None:
        values["samples"] = settings.fit_samples
    return FitSettings(**values)


def _fitted(garment_spec: GarmentSpec, garment, body, fit_settings, settings: GenerateSettings):
    """The fitted garment and its report (as a dict)."""
    from tailor_warp.fit import fit_garment

    guidance: Any = settings.guidance
    if guidance == "ism":
        from tailor_warp.fit.ism import ISMGuidance

        if not settings.model_dir:
            raise InvalidParameterError("guidance 'ism' needs a model: pass --model DIR, a local SD3 diffusers folder")
        text = garment_spec.geometry_description or garment_spec.description
        guidance = ISMGuidance.from_pretrained(settings.model_dir, text, device=fit_settings.device)
    fitted, report = fit_garment(garment, body, garment_spec, guidance=guidance, settings=fit_settings, progress=settings.progress)
    return fitted, report.to_dict()


def _fit_entries(cache_dir: Path, specs: list[GarmentSpec], garments: list, body, fit_keys: list[dict], fit_settings,
                 settings: GenerateSettings, helpers: _Helpers) -> list[tuple[str, dict, Callable[[], Any]]]:
    """The fit stage's cache entries ``(entry_name, key, compute)``, one per garment.

    With ``settings.fit_together`` on CUDA, the first entry computed fits every garment the cache
    does not hold, together, and each of those entries takes its garment's share."""
    entries = [(f"fit:{g.template}", key, partial(_fitted, g, garment, body, fit_settings, settings if i == 0 else helpers.settings))
               for i, (g, garment, key) in enumerate(zip(specs, garments, fit_keys))]
    missing = [i for i, key in enumerate(fit_keys) if settings.force or not is_cached(cache_dir, "fit", key)]
    if not (settings.fit_together and fit_settings.device.startswith("cuda") and settings.guidance == "measure" and len(missing) > 1):
        return entries

    @cache
    def together() -> list[tuple[Any, dict]]:
        from tailor_warp.fit import fit_garments

        items = [(garments[i], specs[i], "measure") for i in missing]
        return [(fitted, report.to_dict()) for fitted, report in fit_garments(items, body, fit_settings, settings.progress)]

    def share(j: int) -> tuple[Any, dict]:
        return together()[j]

    return [(name, key, partial(share, missing.index(i)) if i in missing else compute) for i, (name, key, compute) in enumerate(entries)]


def _layered(specs: list[GarmentSpec], garments: list, settings: GenerateSettings) -> tuple[list, list[dict]]:
    """The garments with the top worn over the bottom or tucked in, where they overlap (see layering)."""
    from tailor_warp.layering import layered_pair

    categories = [g.category for g in specs]
    if "upper" not in categories or "lower" not in categories:
        return garments, []
    top, bottom = categories.index("upper"), categories.index("lower")
    garments = list(garments)
    garments[top], garments[bottom], report = layered_pair(garments[top], garments[bottom], device=settings.device)
    return garments, [report.to_dict()]


def _settled(garments, body, settings: GenerateSettings):
    """The fitted garments re-flattened and settled on the body (``tailor_warp.sim.settle``), with its report."""
    from tailor_warp.sim.settle import settle

    settled, report = settle(body, garments, device=settings.device, progress=settings.progress)
    return settled, report.to_dict()


def _simchecked(garments, body, settings: GenerateSettings):
    from tailor_warp.sim import DrapeSettings, simcheck

    drape = DrapeSettings() if settings.sim_frames is None else DrapeSettings(frames=settings.sim_frames)
    return simcheck(body, garments, settings=drape, device=settings.device, progress=settings.progress)


def _hair(cache_dir: Path, spec: AvatarSpec, body_inputs: dict, body, garments, garment_inputs, device: str,
          settings: GenerateSettings, hits: dict[str, bool]):
    """The groom of ``spec.hair`` grown on the body clear of the (layered, settled) garments, cached."""
    from tailor_warp.cache import source_digest

    key = {"hair": spec.hair, "seed": spec.seed, "body": body_inputs, "garments": garment_inputs, "device": device,
           "density": settings.hair_density, "code": source_digest("tailor_warp.hair", "tailor_warp.kernels")}

    def run():
        from tailor_warp.hair import grow_hair

        return grow_hair(spec.hair, body, garments, density=settings.hair_density, seed=spec.seed, device=device)

    return _cached(cache_dir, "hair", key, run, settings, hits)


def _write_avatar(out_dir: Path, spec: AvatarSpec, body, garments, fit_reports, layering: list[dict], simulated: Callable[[], Any],
                  settings: GenerateSettings, seconds: dict[str, float], hits: dict[str, bool], warnings: list[str],
                  settle_report: dict | None = None, hair=None, textures=None, threads: int = 1) -> tuple[dict[str, Any], Any]:
    """Every file of the avatar, written into a scratch folder that then replaces ``out_dir``; the
    summary and simcheck's result. The texture files and the previews are written in ``threads`` threads.

    ``simulated()`` returns simcheck's result; it is asked for only after every layer and preview
    that does not need it (``seconds["usd"]`` leaves out the wait)."""
    from tailor_warp.body import write_avatar
    from tailor_warp.sim.fabrics import fabric_named  # the preset the texture stage settled: its numbers go in the layer
    from tailor_warp.usd.avatar import author_asset_info
    from tailor_warp.usd.drape import write_drape_layer
    from tailor_warp.usd.garment import write_garment_layer
    from tailor_warp.usd.stage import validation_errors

    started = time.perf_counter()
    scratch = out_dir.with_name(f".{out_dir.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        with span("usd"):
            avatar = write_avatar(scratch / "avatar.usda", body, settings.layer_format)
            author_asset_info(avatar, out_dir.name, spec.prompt, spec.to_dict())
            _write_textures(scratch, garments, textures, threads)
            for garment_spec, garment in zip(spec.garments, garments):
                color = garment_spec.colors_rgb[0] if garment_spec.colors_rgb else None
                write_garment_layer(avatar, garment, **({"color": color} if color else {}), fabric=fabric_named(garment.fabric))
            if hair is not None:
                from tailor_warp.hair import write_hair_layer

                write_hair_layer(avatar, hair, body, device=settings.device)
        writing = time.perf_counter() - started
        started = time.perf_counter()
        if settings.previews:
            from tailor_warp.hair.preview import preview_strands
            from tailor_warp.preview import avatar_meshes, render_previews

            colors = [g.colors_rgb[0] if g.colors_rgb else None for g in spec.garments]
            albedos = [t.albedo for t in textures] if textures else None
            with span("previews"):
                render_previews(avatar_meshes(body, garments, colors, albedos), scratch / "previews", device=settings.device,
                                strands=preview_strands(hair) if hair is not None else None, threads=threads)
        seconds["previews"] = round(time.perf_counter() - started, 3)
        sim = simulated()
        started = time.perf_counter()
        with span("usd"):
            if sim.positions:
                write_drape_layer(avatar, sim.positions, sim.vertex_strain, sim.fps)
            errors = validation_errors(avatar)
        if errors:  # our own writers broke the contract: a bug, not bad input
            raise RuntimeError(f"the avatar written to {out_dir} fails USD validation: {errors}")
        seconds["usd"] = round(writing + time.perf_counter() - started, 3)
        summary = {
            "prompt": spec.prompt,
            "seed": spec.seed,
            # a garment that failed its fit is NOT READY whatever simcheck says of its drape
            "ready": sim.report.ready and all(r["passed"] for r in fit_reports),
            "fit_failures": [f"{g.name}: {line}" for g, r in zip(garments, fit_reports) for line in r["failures"]],
            "avatar": str(out_dir / "avatar.usda"),
            "spec": spec.to_dict(),
            "warnings": warnings,
            "seconds": dict(seconds),
            "cached": dict(hits),
            "fit": {g.name: r for g, r in zip(garments, fit_reports)},
            "layering": layering,
            "settle": settle_report,
            "simcheck": sim.report.to_dict(),
            "hair": hair.figures() if hair is not None else None,
            "texture": {t.name: t.figures for t in textures} if textures else None,
            "versions": {"tailor-warp": __version__, **package_versions()},
        }
        write_json_atomic(scratch / "report.json", summary)
        _replace_folder(scratch, out_dir)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return summary, sim


def _texture(cache_dir: Path, spec: AvatarSpec, body, garments, garment_inputs, settings: GenerateSettings,
             hits: dict[str, bool], threads: int):
    """Every garment's maps and fabric as its spec asks (``tailor_warp.texture``), cached; ``threads``
    garments at once (the maps do not depend on it)."""
    from tailor_warp.cache import source_digest

    key = {"garments": spec.garments, "seed": spec.seed, "inputs": garment_inputs, "backend": settings.texture_backend,
           "model": settings.texture_model, "device": settings.device, "code": source_digest("tailor_warp.texture")}

    def run():
        from tailor_warp.texture.stage import texture_garments

        return texture_garments(spec.garments, garments, spec.seed, settings.texture_backend, settings.texture_model, body,
                                device=settings.device, threads=threads)

    return _cached(cache_dir, "texture", key, run, settings, hits)


def _write_textures(folder: Path, garments, textures, threads: int) -> None:
    """The texture stage's maps under ``garments/textures/``, where the garment layers look for them;
    ``threads`` garments at once (OpenImageIO encodes without the GIL)."""
    if not textures:
        return
    from tailor_warp.texture.stage import write_textures
    from tailor_warp.usd.garment import GARMENT_DIR, garment_id

    with ThreadPoolExecutor(max(1, min(threads, len(textures)))) as pool:
        list(pool.map(lambda pair: write_textures(folder / GARMENT_DIR / "textures", garment_id(pair[0].name), pair[1].maps()),
                      zip(garments, textures)))


def _replace_folder(new: Path, target: Path) -> None:
    """Rename ``new`` onto ``target``; an existing ``target`` is moved aside first, then removed."""
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{uuid.uuid4().hex[:8]}")
        target.rename(old)
    new.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
