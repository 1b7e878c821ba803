"""``tailor bench generate``: one avatar end to end, per-stage seconds, nothing reused from the cache.

The stage cache goes to a fresh temporary folder, so every stage computes; what a process keeps
anyway (Anny's model cache on disk, Warp's compiled kernels) is not rebuilt, as on any machine
after its first run. CPU time and the 1-minute load average are printed beside the wall time,
since this machine is shared. ``avatars_per_hour`` is this one process's rate, one avatar after
another; ``fit_together`` says whether the garments were fitted together on CUDA (one CUDA graph
for all of them, ``--fit-one-by-one`` turns it off). ``tailor bench batch --generate --workers N``
measures N processes sharing the machine and its GPU.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from tailor_warp.pipeline import DEFAULT_PROMPT

    parser.add_argument("--prompt", default=DEFAULT_PROMPT, help="what to generate (default: the demo prompt)")
    parser.add_argument("--iters", type=int, help="fit iterations (default: generate's)")
    parser.add_argument("--samples", type=int, help="fit samples per iteration (default: generate's)")
    parser.add_argument("--frames", type=int, help="simcheck frames at most (default: generate's)")
    parser.add_argument("--device", help="cpu, cuda or cuda:N")
    parser.add_argument("--fit-one-by-one", action="store_true", help="on CUDA, fit the garments one after another, not together")


def measure(args: argparse.Namespace) -> dict:
    from tailor_warp.devices import resolve_device
    from tailor_warp.pipeline import GenerateSettings, generate

    with tempfile.TemporaryDirectory(prefix="tailor-bench-") as scratch:
        settings = GenerateSettings(fit_iterations=args.iters, fit_samples=args.samples, sim_frames=args.frames,
                                    device=args.device, cache_dir=os.path.join(scratch, "cache"), progress=False,
                                    fit_together=not args.fit_one_by_one)
        started, started_cpu = time.perf_counter(), time.process_time()
        summary = generate(args.prompt, os.path.join(scratch, "avatar"), settings=settings)
        total, cpu = time.perf_counter() - started, time.process_time() - started_cpu
    fit = next(iter(summary["fit"].values()), {})
    return {
        "prompt": summary["prompt"],
        "garments": len(summary["fit"]),
        "ready": summary["ready"],
        "device": summary["simcheck"]["device"],
        "fit_iterations": fit.get("iterations"),
        "fit_samples": fit.get("samples"),
        "sim_frames": summary["simcheck"]["frames"],
        "seconds_total": round(total, 2),
        "cpu_seconds_total": round(cpu, 2),
        "avatars_per_hour": round(3600.0 / total, 1),
        # what _fit_entries does with a fresh cache and the measure guidance: together on CUDA, two garments or more
        "fit_together": not args.fit_one_by_one and resolve_device(args.device).startswith("cuda") and len(summary["fit"]) > 1,
        **{f"seconds_{stage}": s for stage, s in summary["seconds"].items()},
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
        "load_average_1min": os.getloadavg()[0],
    }
