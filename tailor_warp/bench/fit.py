"""``tailor bench fit``: one garment fitted to one body with the default settings, timed.

The garment is the ``--template`` (tshirt by default) built for the average Anny body, with a hem
and sleeve target when the template has them; the fit runs ``--iterations`` (600) with
``--samples`` surface samples per iteration (by default the fit's own: the paper's 50 000 on
CUDA, 5 000 on the CPU, see ``FitSettings.samples_on``). Timed: the whole of
``fit_garment`` (setup, factorization, iterations, the report), after untimed short fits that
compile the Warp kernels and, on CUDA, capture and replay a graph (alone and together). On the
CPU the fit itself runs torch on one thread, like Warp's CPU backend. ``seconds_per_iteration``
divides the whole time by the iteration count, so it includes the setup; ``iterations_seconds``
is the iterations alone. On CUDA the iterations replay one captured CUDA graph (``cuda_graph``)
unless ``--eager``.

With several templates (``--template tshirt,trousers``) each is fitted alone, then all of them
together (:func:`tailor_warp.fit.fit_garments`: on CUDA one graph runs every garment's iteration);
the row has both wall times (reports included), their ratio and the largest difference between
the two fits' vertices; ``rows`` and ``rows_one_by_one`` are each garment's report figures.
On the CPU the garments are fitted one after another either way.

``--profile`` fits once more (the garments together where there are several) under torch's
profiler (``tailor_warp.gpu_busy``): ``profile`` has the share of wall time the GPU was busy over
the whole fit and over its setup-free parts (``fit iterations``, ``fit report``), which says
whether the iterations are bound by the device or by the host launching them. The profiler slows
launches, so that fit is not one of the timed ones.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--template", default="tshirt",
                        help="template to fit, or several comma-separated to time them fitted together (default: %(default)s)")
    parser.add_argument("--iterations", type=int, default=600, help="iterations (default: %(default)s)")
    parser.add_argument("--samples", type=int, help="surface samples per iteration (default: 50000 on CUDA, 5000 on the CPU)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: CUDA when available)")
    parser.add_argument("--eager", action="store_true", help="launch every iteration's kernels one by one (no CUDA graph)")
    parser.add_argument("--profile", action="store_true", help="one fit more under the profiler: the GPU's busy share (CUDA)")


def measure(args: argparse.Namespace) -> dict:
    from tailor_warp.body import build_body
    from tailor_warp.devices import resolve_device
    from tailor_warp.fit import FitSettings, fit_garment, fit_garments
    from tailor_warp.fit.graph import WARMUP_ITERATIONS
    from tailor_warp.gpu_busy import check_traceable

    device = resolve_device(args.device)
    if args.profile:
        check_traceable(device)
    body = build_body()
    items = [_item(template, body, device) for template in args.template.split(",")]
    # compile, and on CUDA capture and replay a graph both ways, so neither timing carries the first capture
    warmup = FitSettings(iterations=WARMUP_ITERATIONS + 2, samples=1000, device=device)
    for garment, spec, guidance in items:
        fit_garment(garment, body, spec, guidance, settings=warmup)
    if len(items) > 1:
        fit_garments(items, body, settings=warmup)
    settings = FitSettings(iterations=args.iterations, samples=args.samples, device=device, cuda_graph=not args.eager)
    started = time.perf_counter()
    alone = [fit_garment(garment, body, spec, guidance, settings=settings) for garment, spec, guidance in items]
    seconds_alone = time.perf_counter() - started
    profile = {"profile": _profile(items, body, settings)} if args.profile else {}
    if len(items) == 1:
        return {**_row(*alone[0], device), **profile}
    started = time.perf_counter()
    together = fit_garments(items, body, settings=settings)
    seconds_together = time.perf_counter() - started
    return {
        "templates": [g.template for g, _ in alone],
        "vertices": [len(g.vertices) for g, _ in alone],
        "iterations": settings.iterations,
        "samples": alone[0][1].samples,
        "device": device,
        "cuda_graph": together[0][1].cuda_graph,
        "seconds_one_by_one": round(seconds_alone, 3),
        "seconds_together": round(seconds_together, 3),
        "together_speedup": round(seconds_alone / seconds_together, 2),
        # the same fits: on CUDA they differ by the atomic float sums' order only
        "max_vertex_difference_mm": round(max(float(np.abs(a.vertices - b.vertices).max()) for (a, _), (b, _) in zip(alone, together))
                                          * 1000.0, 4),
        "rows": [_row(g, r, device) for g, r in together],
        "rows_one_by_one": [_row(g, r, device) for g, r in alone],
        **profile,
    }


def _profile(items, body, settings) -> dict:
    """The GPU's busy share over one more fit of ``items`` (together), traced by the profiler."""
    from tailor_warp.fit import fit_garments
    from tailor_warp.gpu_busy import traced

    with traced() as trace:
        started = time.perf_counter()
        fit_garments(items, body, settings=settings)
        seconds = time.perf_counter() - started
    busy = trace[0].busy_seconds()
    return {"seconds": round(seconds, 3), "gpu_busy_seconds": round(busy, 4), "gpu_busy_share": round(busy / seconds, 4),
            "stages": trace[0].span_rows()}


def _item(template: str, body, device: str):
    """``(garment, garment_spec, "measure")`` for ``template`` on ``body``, with a hem and sleeve target where it has them."""
    from tailor_warp.garments import build_garment
    from tailor_warp.spec import GarmentSpec

    garment = build_garment(template, body, device=device)
    fit = {}
    if any(k.startswith("hem") for k in garment.boundaries):
        fit["length"] = "hip" if garment.category == "upper" else "knee"
    if any(k.startswith("cuff") for k in garment.boundaries):
        fit["sleeve"] = "elbow"
    return garment, GarmentSpec(category=garment.category, template=garment.template, fit=fit), "measure"


def _row(garment, report, device: str) -> dict:
    return {
        "template": garment.template,
        "vertices": len(garment.vertices),
        "iterations": report.iterations,
        "samples": report.samples,
        "seconds": round(report.seconds, 3),
        "seconds_per_iteration": round(report.seconds / max(report.iterations, 1), 4),
        "iterations_seconds": round(report.iterations_seconds, 3),
        "cuda_graph": report.cuda_graph,
        "device": device,
        "penetration_share": report.penetration_share,
        "max_target_error_cm": round(max((t.error_cm for t in report.targets), default=0.0), 3),
        "min_angle_deg": round(report.min_angle_after_deg, 2),
    }
