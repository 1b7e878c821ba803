"""``tailor bench generate``: one avatar end to end, per-stage seconds, nothing reused from the cache.

The stage cache goes to a fresh temporary folder, so every stage computes; what a process keeps
anyway (Anny's model cache on disk, Warp's compiled kernels) is not rebuilt, as on any machine
after its first run. CPU time and the 1-minute load average are printed beside the wall time,
since this machine is shared. ``avatars_per_hour`` is this one process's rate, one avatar after
another; ``fit_together`` says whether the garments were fitted together on CUDA (one CUDA graph
for all of them, ``--fit-one-by-one`` turns it off). ``tailor bench batch --generate --workers N``
measures N processes sharing the machine and its GPU.

``--avatars N`` generates N avatars one after another in this process, seeds ``seed`` to
``seed + N - 1``, each with a stage cache of its own. The first pays what a process pays once
(imports, Anny's model into memory, Warp's modules loaded, the body's UV segmentation); the
others are what a batch worker pays per avatar, since a worker process serves many jobs. The
first avatar's figures keep their keys; the others' means are the ``warm_`` keys, and
``warm_avatars_per_hour`` is their rate.

``--profile`` generates one more avatar under torch's profiler (``tailor_warp.gpu_busy``) and
reports, for it and for each stage, the share of wall time the GPU was busy: what a stage has
left to gain on the device, against what its host code costs. The profiler slows launches, so
that avatar's times are not among the timed ones.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from tailor_warp.pipeline import DEFAULT_PROMPT

    parser.add_argument("--prompt", default=DEFAULT_PROMPT, help="what to generate (default: the demo prompt)")
    parser.add_argument("--iters", type=int, help="fit iterations (default: generate's)")
    parser.add_argument("--samples", type=int, help="fit samples per iteration (default: generate's)")
    parser.add_argument("--frames", type=int, help="simcheck frames at most (default: generate's)")
    parser.add_argument("--device", help="cpu, cuda or cuda:N")
    parser.add_argument("--fit-one-by-one", action="store_true", help="on CUDA, fit the garments one after another, not together")
    parser.add_argument("--seed", type=int, default=0, help="the first avatar's seed (default 0)")
    parser.add_argument("--avatars", type=int, default=1,
                        help="avatars generated one after another in this process (default 1); the second on are the warm figures")
    parser.add_argument("--profile", action="store_true",
                        help="one avatar more under the profiler: the share of each stage's time the GPU was busy (CUDA)")


def measure(args: argparse.Namespace) -> dict:
    from tailor_warp.devices import resolve_device
    from tailor_warp.errors import check_range
    from tailor_warp.gpu_busy import check_traceable

    check_range("bench generate", "avatars", args.avatars, 1, 100)
    if args.profile:
        check_traceable(resolve_device(args.device))
    runs = [_one_avatar(args, args.seed + k) for k in range(args.avatars)]
    first = runs[0]
    row = {
        "prompt": first["summary"]["prompt"],
        "garments": len(first["summary"]["fit"]),
        "ready": first["summary"]["ready"],
        "failures": _failures(first["summary"]),
        "device": first["summary"]["simcheck"]["device"],
        "fit_iterations": first["fit"].get("iterations"),
        "fit_samples": first["fit"].get("samples"),
        "sim_frames": first["summary"]["simcheck"]["frames"],
        "seconds_total": round(first["seconds"], 2),
        "cpu_seconds_total": round(first["cpu_seconds"], 2),
        "avatars_per_hour": round(3600.0 / first["seconds"], 1),
        # what _fit_entries does with a fresh cache and the measure guidance: together on CUDA, two garments or more
        "fit_together": not args.fit_one_by_one and resolve_device(args.device).startswith("cuda") and len(first["summary"]["fit"]) > 1,
        **{f"seconds_{stage}": s for stage, s in first["summary"]["seconds"].items()},
    }
    warm = runs[1:]
    if warm:
        total = sum(r["seconds"] for r in warm) / len(warm)
        row.update({
            "warm_avatars": len(warm),
            "warm_ready": [r["summary"]["ready"] for r in warm],
            "warm_failures": [_failures(r["summary"]) for r in warm],
            "warm_seconds_total": round(total, 2),
            "warm_cpu_seconds_total": round(sum(r["cpu_seconds"] for r in warm) / len(warm), 2),
            "warm_avatars_per_hour": round(3600.0 / total, 1),
            **{f"warm_seconds_{stage}": round(float(np.mean([r["summary"]["seconds"][stage] for r in warm if stage in r["summary"]["seconds"]])), 3)
               for stage in first["summary"]["seconds"]},
        })
    if args.profile:
        from tailor_warp.gpu_busy import traced

        with traced() as trace:
            profiled = _one_avatar(args, args.seed + args.avatars)
        busy = trace[0].busy_seconds()
        row["profile"] = {"seconds": round(profiled["seconds"], 2), "gpu_busy_seconds": round(busy, 3),
                          "gpu_busy_share": round(busy / profiled["seconds"], 4), "stages": trace[0].span_rows()}
    row.update(peak_rss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024), load_average_1min=os.getloadavg()[0])
    return row


def _failures(summary: dict) -> list[str]:
    """Why an avatar is NOT READY (its simcheck failures and fit failures); empty when READY."""
    return list(summary["simcheck"]["failures"]) + list(summary["fit_failures"])


def _one_avatar(args: argparse.Namespace, seed: int) -> dict:
    """One avatar of ``seed`` into a scratch folder with a fresh stage cache: its summary and times."""
    from tailor_warp.pipeline import GenerateSettings, generate

    with tempfile.TemporaryDirectory(prefix="tailor-bench-") as scratch:
        settings = GenerateSettings(fit_iterations=args.iters, fit_samples=args.samples, sim_frames=args.frames,
                                    device=args.device, cache_dir=os.path.join(scratch, "cache"), progress=False,
                                    fit_together=not args.fit_one_by_one)
        started, started_cpu = time.perf_counter(), time.process_time()
        summary = generate(args.prompt, os.path.join(scratch, "avatar"), seed=seed, settings=settings)
        seconds, cpu = time.perf_counter() - started, time.process_time() - started_cpu
    return {"summary": summary, "seconds": seconds, "cpu_seconds": cpu, "fit": next(iter(summary["fit"].values()), {})}
